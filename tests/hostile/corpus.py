#!/usr/bin/env python3
"""Hostile and careless input for the `rescan` CLI (docs/cli.md, "Hostile input").

   python3 tests/hostile/corpus.py make  --rescan build/rescan --work DIR   # write the corpus, list the cases
   python3 tests/hostile/corpus.py check --rescan build/rescan --work DIR   # write it and run every case

Every case is one command line with its expected exit code and the first words of its one-line message
(`rescan: error: ...`, paths written as <input>, <out>, <work>), plus, for some, what must (not) be on disk
afterwards. Inputs are generated here (no binary files in the repository): PLY files with broken headers
and data, scans in millimetres or Z-up, piles of identical points, labelled first scans with bad ids,
datasets with broken scenes, model stores with bad contents, output folders that are locked, hold debris of
a crashed run or links out of them, a FIFO, a file size limit. bench/hostile_inputs.sh runs the same inputs
through info, init, step and batch and reports time and memory.
"""
import argparse
import fcntl
import hashlib
import json
import math
import os
import random
import resource
import shutil
import signal
import struct
import subprocess
import sys

# ---- PLY writing --------------------------------------------------------------------------------------------

REF_PROPS = [("float", "x"), ("float", "y"), ("float", "z"), ("float", "nx"), ("float", "ny"), ("float", "nz"),
             ("uchar", "red"), ("uchar", "green"), ("uchar", "blue"), ("float", "radius"), ("int", "class_idx"),
             ("int", "instance_idx")]


def ply_bytes(points, fmt="binary_little_endian", props=REF_PROPS, comments=()):
    """points: tuples in the order of `props` (reference layout by default)."""
    head = ["ply", "format %s 1.0" % fmt] + ["comment " + c for c in comments]
    head += ["element vertex %d" % len(points)] + ["property %s %s" % p for p in props] + ["end_header"]
    out = ("\n".join(head) + "\n").encode()
    if fmt == "ascii":
        return out + "".join(" ".join(repr(v) if isinstance(v, float) else str(v) for v in p) + "\n"
                             for p in points).encode()
    code = {"float": "f", "double": "d", "uchar": "B", "int": "i", "uint": "I", "short": "h"}
    end = "<" if fmt == "binary_little_endian" else ">"
    row = struct.Struct(end + "".join(code[t] for t, _ in props))
    return out + b"".join(row.pack(*p) for p in points)


def room(spacing=0.1, scale=1.0, swap_yz=False, labels=True, moved=0.0):
    """A 4 x 4 m room (Y-up, metres): floor (class 2, instance 4), four walls (class 1, instances 0..3),
    a table (class 7, instance 5) and a chair (class 5, instance 6); `moved` shifts the chair along x."""
    pts = []

    def add(x, y, z, n, cls, inst, col):
        if swap_yz:
            y, z = z, y
            n = (n[0], n[2], n[1])
        pts.append((x * scale, y * scale, z * scale) + n + col + (spacing * scale, cls, inst))

    steps = int(round(4.0 / spacing))
    for i in range(steps + 1):
        for j in range(steps + 1):
            add(-2 + i * spacing, 0.0, -2 + j * spacing, (0.0, 1.0, 0.0), 2, 4, (120, 110, 100))
    rows = int(round(2.5 / spacing))
    for i in range(steps + 1):
        t = -2 + i * spacing
        for j in range(1, rows + 1):
            y = j * spacing
            add(-2.0, y, t, (1.0, 0.0, 0.0), 1, 0, (200, 200, 200))
            add(2.0, y, t, (-1.0, 0.0, 0.0), 1, 1, (200, 200, 200))
            add(t, y, -2.0, (0.0, 0.0, 1.0), 1, 2, (200, 200, 200))
            add(t, y, 2.0, (0.0, 0.0, -1.0), 1, 3, (200, 200, 200))

    def box(x0, x1, y0, y1, z0, z1, cls, inst, col):
        s = spacing / 2
        nx, ny, nz = [max(1, int(round((b - a) / s))) for a, b in ((x0, x1), (y0, y1), (z0, z1))]
        for i in range(nx + 1):
            for k in range(nz + 1):
                add(x0 + i * (x1 - x0) / nx, y1, z0 + k * (z1 - z0) / nz, (0.0, 1.0, 0.0), cls, inst, col)
        for j in range(ny + 1):
            for i in range(nx + 1):
                x = x0 + i * (x1 - x0) / nx
                y = y0 + j * (y1 - y0) / ny
                add(x, y, z0, (0.0, 0.0, -1.0), cls, inst, col)
                add(x, y, z1, (0.0, 0.0, 1.0), cls, inst, col)
            for k in range(nz + 1):
                z = z0 + k * (z1 - z0) / nz
                y = y0 + j * (y1 - y0) / ny
                add(x0, y, z, (-1.0, 0.0, 0.0), cls, inst, col)
                add(x1, y, z, (1.0, 0.0, 0.0), cls, inst, col)

    box(-0.6, 0.6, 0.0, 0.75, -0.4, 0.4, 7, 5, (150, 90, 40))
    box(1.0 + moved, 1.45 + moved, 0.0, 0.9, 0.9, 1.35, 5, 6, (40, 90, 150))
    if not labels:
        pts = [p[:10] for p in pts]
    return pts


UNLABELLED = REF_PROPS[:10]
XYZ = "property float x\nproperty float y\nproperty float z\n"


def hdr(body, fmt="ascii"):
    return ("ply\nformat %s 1.0\n%send_header\n" % (fmt, body)).encode()


# ---- the corpus ---------------------------------------------------------------------------------------------


class Corpus:
    def __init__(self, work, rescan):
        self.work = os.path.abspath(work)
        self.rescan = os.path.abspath(rescan)
        self.cases = []
        self.plys = []      # every generated PLY input (for the bench)
        self.datasets = []  # every generated dataset (for the bench)

    def path(self, *parts):
        p = os.path.join(self.work, *parts)
        os.makedirs(os.path.dirname(p), exist_ok=True)
        return p

    def ply(self, name, data, bench=True):
        p = self.path("ply", name)
        with open(p, "wb") as f:
            f.write(data)
        if bench:
            self.plys.append(p)
        return p

    def case(self, name, args, rc, says, **extra):
        c = {"name": name, "args": args, "rc": rc, "says": says}
        if "--out" in args:
            c["out"] = args[args.index("--out") + 1]
        c.update(extra)
        self.cases.append(c)

    def info(self, name, data, rc, says, **extra):
        p = self.ply(name + ".ply", data)
        self.case("info/" + name, ["info", p], rc, says, input=p, **extra)
        return p

    def dataset(self, name, scenes, scene_list=None, bench=True):
        """scenes: {scene: {k: ply bytes} plus optional 'txt': {k: text}, 'truth': text}"""
        root = self.path("datasets", name, "x")[:-2]
        shutil.rmtree(root, ignore_errors=True)
        os.makedirs(root)
        for scene, files in scenes.items():
            if files is None:
                continue  # listed but missing
            gt = os.path.join(root, scene, "gt_segmentation")
            os.makedirs(gt)
            for k, data in files.get("ply", {}).items():
                with open(os.path.join(gt, "%s_%s.ply" % (scene, k)), "wb") as f:
                    f.write(data)
            for k, text in files.get("txt", {}).items():
                with open(os.path.join(gt, "%s_%s.txt" % (scene, k)), "wb") as f:
                    f.write(text.encode() if isinstance(text, str) else text)
            if "truth" in files:
                with open(os.path.join(root, scene, "truth.json"), "w") as f:
                    f.write(files["truth"])
        with open(os.path.join(root, "scene_list.txt"), "wb") as f:
            f.write((scene_list if scene_list is not None else "\n".join(scenes) + "\n").encode())
        if bench:
            self.datasets.append(root)
        return root

    def out(self, name):
        p = os.path.join(self.work, "out", name)
        shutil.rmtree(p, ignore_errors=True)
        return p

    def build(self):
        shutil.rmtree(self.work, ignore_errors=True)
        os.makedirs(self.work)
        t0 = room()
        t1 = room(moved=0.3, labels=False)
        good0 = self.ply("good_0.ply", ply_bytes(t0), bench=False)
        good1 = self.ply("good_1.ply", ply_bytes(t1, props=UNLABELLED), bench=False)
        store = os.path.join(self.work, "store")
        subprocess.run([self.rescan, "-q", "init", good0, "--out", store], check=True, stdout=subprocess.DEVNULL)
        self.good0, self.good1, self.store = good0, good1, store
        self.headers()
        self.data()
        self.labels()
        self.units()
        self.files()
        self.outputs()
        self.datasets_()
        self.stores()
        self.usage()
        return self

    # -- PLY headers: each a one-line error naming the file and the header line
    def headers(self):
        I = "<input>: "
        self.info("empty", b"", 2, I + "empty file")
        self.info("no_magic", b"plx\nformat ascii 1.0\n", 2, I + "missing 'ply' magic")
        self.info("zip", b"PK\x03\x04 not a ply", 2, I + "missing 'ply' magic")
        self.info("no_format", b"ply\ncomment x\nend_header\n", 2, I + "no format line")
        self.info("unknown_format", b"ply\nformat binary 1.0\nend_header\n", 2, I + "header line 2: unknown format 'binary'")
        self.info("format_version", b"ply\nformat ascii 2.0\nend_header\n", 2, I + "header line 2: unsupported format version")
        self.info("format_twice", b"ply\nformat ascii 1.0\nformat ascii 1.0\nend_header\n", 2, I + "header line 3: duplicate format")
        self.info("element_before_format", b"ply\nelement vertex 1\nend_header\n", 2, I + "header line 2: element before the format")
        self.info("property_before_element", hdr(XYZ), 2, I + "header line 3: property before any element")
        self.info("unknown_type", hdr("element vertex 1\nproperty flaot x\n"), 2, I + "header line 4: unknown property type 'flaot'")
        self.info("list_count_float", hdr("element face 1\nproperty list float int vertex_indices\n"), 2,
                  I + "header line 4: list count type 'float' is not an integer type")
        self.info("negative_count", hdr("element vertex -5\n"), 2, I + "header line 3: bad element count '-5'")
        self.info("count_overflow", hdr("element vertex 99999999999999999999999\n"), 2, I + "header line 3: bad element count")
        self.info("duplicate_element", hdr("element vertex 0\n" + XYZ + "element vertex 0\n"), 2,
                  I + "header line 7: duplicate element 'vertex'")
        self.info("duplicate_property", hdr("element vertex 0\n" + XYZ + "property float x\n"), 2,
                  I + "header line 7: duplicate property 'x' in element 'vertex'")
        props = "".join("property float p%d\n" % i for i in range(200000))
        self.info("200k_properties", hdr("element vertex 1\n" + props), 2,
                  I + "header line 1028: element 'vertex' has more than 1024 properties")
        self.info("40k_properties", hdr("element vertex 1\n" + props[: len(props) // 5]), 2,
                  I + "header line 1028: element 'vertex' has more than 1024 properties")
        elements = "".join("element e%d 0\n" % i for i in range(100000))
        self.info("100k_elements", hdr(elements), 2, I + "header line 259: more than 256 elements")
        comments = "".join("comment %d\n" % i for i in range(200000))
        self.info("200k_comments", hdr(comments + "element vertex 0\n" + XYZ), 0, "")
        self.info("no_end_header", b"ply\nformat ascii 1.0\nelement vertex 1\n" + XYZ.encode(), 2, I + "no end_header")
        self.info("end_header_extra", b"ply\nformat ascii 1.0\nend_header extra\n", 2, I + "header line 3: bad end_header line")
        self.info("unknown_keyword", hdr("element vertex 1\nmystery 1\n"), 2, I + "header line 4: unknown header keyword 'mystery'")
        self.info("escape_keyword", hdr("element vertex 1\n\x1b]0;owned\x07 1\n"), 2,
                  I + "header line 4: unknown header keyword '\\x1b]0;owned\\x07'")
        self.info("header_only_garbage", b"ply\n" + bytes(range(256)) * 4, 2,
                  I + "header line 2: unknown header keyword '\\x00\\x01")

    # -- PLY data: truncation, bad values
    def data(self):
        I = "<input>: "
        one = hdr("element vertex 1\n" + XYZ)
        self.info("no_vertex_element", hdr("element point 1\n" + XYZ) + b"1 2 3\n", 2, I + "no vertex element")
        self.info("missing_z", hdr("element vertex 1\nproperty float x\nproperty float y\n") + b"1 2\n", 2,
                  I + "vertex element has no 'z' property")
        self.info("partial_normals", hdr("element vertex 1\n" + XYZ + "property float nx\n") + b"1 2 3 0\n", 2,
                  I + "vertex element has only some of the normal properties")
        self.info("partial_colours", hdr("element vertex 1\n" + XYZ + "property uchar red\n") + b"1 2 3 0\n", 2,
                  I + "vertex element has only some of the colour properties")
        self.info("x_is_list", hdr("element vertex 1\nproperty list uchar float x\nproperty float y\nproperty float z\n")
                  + b"1 1 2 3\n", 2, I + "vertex property 'x' is a list")
        self.info("truncated_binary", hdr("element vertex 10\n" + XYZ, "binary_little_endian") + b"\0" * 56, 2,
                  I + "truncated data: expected 120 bytes of vertex data, file has 56")
        self.info("huge_count_binary", hdr("element vertex 4000000000000\n" + XYZ, "binary_little_endian") + b"\0" * 12, 2,
                  I + "truncated data: expected 48000000000000 bytes of vertex data, file has 12")
        self.info("truncated_ascii", hdr("element vertex 3\n" + XYZ) + b"1 2 3\n", 2,
                  I + "truncated data: element 'vertex' declares 3 rows")
        self.info("trailing_bytes", hdr("element vertex 1\n" + XYZ, "binary_little_endian") + b"\0" * 20, 2,
                  I + "8 trailing bytes after the last element")
        self.info("token_not_number", one + b"1 two 3\n", 2, I + "line 8: 'two' is not a valid float")
        self.info("value_out_of_range", hdr("element vertex 1\n" + XYZ + "property uchar red\nproperty uchar green\n"
                                            "property uchar blue\n") + b"1 2 3 300 0 0\n", 2,
                  I + "line 11: value '300' is out of range for uchar")
        self.info("nan_coordinate", one + b"nan 2 3\n", 2, I + "vertex 0 has a non-finite coordinate")
        self.info("inf_coordinate", one + b"1 inf 3\n", 2, I + "vertex 0 has a non-finite coordinate")
        self.info("float_overflow", one + b"1e39 2 3\n", 2, I + "line 8: value '1e39' is out of range for float")
        self.info("nan_binary", hdr("element vertex 1\n" + XYZ, "binary_little_endian") + struct.pack("<3f", math.nan, 0, 0), 2,
                  I + "vertex 0 has a non-finite coordinate")
        self.info("too_many_tokens", one + b"1 2 3 4\n", 2, I + "line 8: too many values for vertex 0")
        face = "element vertex 3\n" + XYZ + "element face 1\nproperty list uchar int vertex_indices\n"
        self.info("face_index_out_of_range", hdr(face) + b"0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n", 2,
                  I + "face 0: vertex index 7 out of range")
        self.info("face_two_vertices", hdr(face) + b"0 0 0\n1 0 0\n0 1 0\n2 0 1\n", 2,
                  I + "face 0 has 2 vertices, at least 3 needed")
        self.info("absurd_list_count", hdr("element vertex 0\n" + XYZ + "element face 1\nproperty list uint int vertex_indices\n",
                                           "binary_little_endian") + struct.pack("<I", 0xFFFFFFFF), 2,
                  I + "face 0: list 'vertex_indices' count 4294967295 needs")
        self.info("label_not_int32", hdr("element vertex 1\n" + XYZ + "property double class_idx\n") + b"0 0 0 1e20\n", 2,
                  I + "vertex 0: property 'class_idx' value 1e+20 does not fit a 32-bit integer")
        self.info("big_endian_room", ply_bytes(room(), fmt="binary_big_endian"), 0, "")
        self.info("ascii_room", ply_bytes(room(spacing=0.2), fmt="ascii"), 0, "")
        self.info("zero_points", ply_bytes([]), 0, "")

    # -- labelled first scans: init validates what the loader and step validate
    def labels(self):
        I = "<input>: "
        p = self.ply("t0_empty_labelled.ply", ply_bytes([]))
        self.case("init/empty_labelled", ["init", p, "--out", self.out("init_empty")], 2,
                  I + "the first scan has no points", input=p)
        p = self.ply("t0_empty_unlabelled.ply", ply_bytes([], props=UNLABELLED))
        self.case("init/empty_unlabelled", ["init", p, "--out", self.out("init_empty2")], 2,
                  I + "the first scan has no points", input=p)
        p = self.ply("t0_unlabelled.ply", ply_bytes(room(labels=False), props=UNLABELLED))
        self.case("init/unlabelled", ["init", p, "--out", self.out("init_unlabelled")], 2,
                  I + "the first scan needs class and instance labels", input=p)
        neg = [q[:10] + ((-3,) if q[11] == 6 else (q[10],)) + (q[11],) for q in room()]
        p = self.ply("t0_negative_class.ply", ply_bytes(neg))
        self.case("init/negative_class", ["init", p, "--out", self.out("init_neg")], 2,
                  "initModel: scan '<input>': model: object 6 has the negative class id -3", input=p,
                  absent=["<out>"])
        big = [q[:11] + ((2147483647,) if q[11] == 6 else (q[11],)) for q in room()]
        p = self.ply("t0_uid_int32_max.ply", ply_bytes(big))
        self.case("init/uid_int32_max", ["init", p, "--out", self.out("init_big")], 2,
                  "initModel: scan '<input>': model: object uid 2147483647 is above the largest uid", input=p)
        unk = [q[:10] + ((777,) if q[11] == 6 else (q[10],)) + (q[11],) for q in room()]
        p = self.ply("t0_unknown_class.ply", ply_bytes(unk))
        self.case("init/unknown_class_warns_once", ["init", p, "--out", self.out("init_unknown")], 0, "",
                  input=p, warns=["<input>: class id 777 is not in the class table"])
        same = [room()[0]] * 70000
        p = self.ply("t0_70k_identical.ply", ply_bytes(same))
        self.case("init/70k_identical", ["init", p, "--out", self.out("init_identical")], 0, "", input=p)
        p = self.ply("t1_70k_identical.ply", ply_bytes([q[:10] for q in same], props=UNLABELLED))
        # One distinct point shows no floor to register by: refused naming the file; taken as it is (the
        # collapse of coincident points is what these cases test), it runs.
        self.case("step/70k_identical_unregistrable", ["step", "--model", self.store, "--scan", p, "--previous",
                                                       self.good0, "--out", self.out("step_identical_reg"),
                                                       "--no-pictures", "--iterations", "200"],
                  2, "<input>: cannot register the scan to the model: no floor found in the scan", input=p)
        self.case("step/70k_identical", ["step", "--model", self.store, "--scan", p, "--previous", self.good0,
                                         "--out", self.out("step_identical"), "--no-pictures", "--iterations", "200",
                                         "--no-register"],
                  0, "", input=p)
        rnd = random.Random(1)
        jitter = [(q[0] + rnd.uniform(-1e-3, 1e-3), q[1] + rnd.uniform(-1e-3, 1e-3), q[2] + rnd.uniform(-1e-3, 1e-3))
                  + q[3:10] for q in same]
        p = self.ply("t1_70k_within_1mm.ply", ply_bytes(jitter, props=UNLABELLED))
        self.case("step/70k_within_1mm", ["step", "--model", self.store, "--scan", p, "--previous", self.good0,
                                          "--out", self.out("step_jitter"), "--no-pictures", "--iterations", "200",
                                          "--no-register"],
                  0, "", input=p, points_out=("segmented.ply", len(jitter)))
        pile = room(labels=False) + [room(labels=False)[0]] * 20000
        p = self.ply("t1_room_with_pile.ply", ply_bytes(pile, props=UNLABELLED))
        self.case("step/room_with_20k_pile", ["step", "--model", self.store, "--scan", p, "--previous", self.good0,
                                              "--out", self.out("step_pile"), "--no-pictures", "--iterations", "200"],
                  0, "", input=p, points_out=("segmented.ply", len(pile)))

    # -- units and up axis, checked before any grid
    def units(self):
        I = "<input>: "
        mm = self.ply("t0_millimetres.ply", ply_bytes(room(scale=1000.0)))
        self.case("init/millimetres", ["init", mm, "--out", self.out("init_mm")], 2,
                  I + "the scan is 4000 m across, wider than any room (200 m); it looks like millimetres: use --scale 0.001",
                  input=mm)
        self.case("init/millimetres_scaled", ["init", mm, "--scale", "0.001", "--out", self.out("init_mm_ok")], 0, "")
        cm = self.ply("t0_centimetres.ply", ply_bytes(room(scale=100.0)))
        self.case("init/centimetres", ["init", cm, "--out", self.out("init_cm")], 2,
                  I + "the scan is 400 m across, wider than any room (200 m); it looks like centimetres: use --scale 0.01",
                  input=cm)
        zup = self.ply("t0_z_up.ply", ply_bytes(room(swap_yz=True)))
        self.case("init/z_up", ["init", zup, "--out", self.out("init_zup")], 2,
                  I + "the floor is at the low end of z, not of y: it looks Z-up: use --up z", input=zup)
        mm1 = self.ply("t1_millimetres.ply", ply_bytes(room(scale=1000.0, labels=False), props=UNLABELLED))
        self.case("step/millimetres", ["step", "--model", self.store, "--scan", mm1, "--out", self.out("step_mm"),
                                       "--no-pictures"], 2, I + "the scan is 4000 m across", input=mm1)
        z1 = self.ply("t1_z_up.ply", ply_bytes(room(swap_yz=True, labels=False), props=UNLABELLED))
        self.case("step/z_up", ["step", "--model", self.store, "--scan", z1, "--out", self.out("step_zup"),
                                "--no-pictures"], 2, I + "the floor is at the low end of z, not of y: it looks Z-up", input=z1)
        self.case("info/millimetres_noted", ["info", mm], 0, "", stdout_has=["problem     the scan is 4000 m across"])
        far = self.ply("t1_kilometres_off.ply", ply_bytes(room(scale=1e6, labels=False), props=UNLABELLED))
        self.case("step/absurd_extent", ["step", "--model", self.store, "--scan", far, "--out", self.out("step_far"),
                                         "--no-pictures"], 2, I + "the scan is", input=far)

    # -- inputs that are not regular files
    def files(self):
        fifo = self.path("ply", "fifo.ply")
        os.mkfifo(fifo)
        self.case("info/fifo", ["info", fifo], 2, "<input>: is a FIFO (named pipe), expected a file", input=fifo)
        self.case("init/fifo", ["init", fifo, "--out", self.out("init_fifo")], 2, "<input>: is a FIFO (named pipe)", input=fifo)
        self.case("info/folder", ["info", self.work], 2, "<input>: is a folder, expected a file", input=self.work)
        self.case("info/missing", ["info", self.path("ply", "missing.ply")], 2,
                  "<input>: cannot open (No such file or directory)", input=self.path("ply", "missing.ply"))
        self.case("info/device", ["info", "/dev/null"], 2, "<input>: is a device, expected a file", input="/dev/null")
        odd = self.path("ply", "odd\nname\x1b[31m.ply")
        with open(odd, "wb") as f:
            f.write(b"not a ply")
        self.case("info/escape_in_file_name", ["info", odd], 2, "<input>: missing 'ply' magic", input=odd)

    # -- outputs: never into an input, one run per folder, no debris, no links out
    def outputs(self):
        ds = self.dataset("clean", {"s": {"ply": {0: ply_bytes(room()), 1: ply_bytes(room(moved=0.3))}}}, bench=False)
        gt = os.path.join(ds, "s", "gt_segmentation")
        self.case("baseline/out_is_ground_truth", ["baseline", "static", ds, "--out", gt], 2,
                  "<out>: output folder is inside the input <dataset>", dataset=ds, out=gt, unchanged=[gt])
        self.case("batch/out_is_dataset", ["batch", ds, "--out", ds, "--no-pictures"], 2,
                  "<out>: output folder is the input <dataset>", dataset=ds, out=ds, unchanged=[gt])
        self.case("run/out_inside_dataset", ["run", ds, "s", "--out", os.path.join(ds, "s"), "--no-pictures"], 2,
                  "<out>: output folder is inside the input <dataset>", dataset=ds, out=os.path.join(ds, "s"))
        self.case("export_eval/out_inside_dataset", ["export-eval", ds, self.work, "--out", os.path.join(ds, "x")], 2,
                  "<out>: output folder is inside the input <dataset>", dataset=ds, out=os.path.join(ds, "x"))
        loose = self.path("loose", "t0.ply")
        shutil.copy(self.good0, loose)
        self.case("init/out_holds_scan", ["init", loose, "--out", os.path.dirname(loose)], 2,
                  "<out>: output folder holds the input <input>", input=loose, out=os.path.dirname(loose),
                  unchanged=[loose])
        self.case("init/out_in_dataset", ["init", os.path.join(gt, "s_0.ply"), "--out", os.path.join(ds, "s", "model")], 2,
                  "<out>: output folder is inside the input <dataset>", dataset=ds, out=os.path.join(ds, "s", "model"))
        self.case("step/out_inside_store", ["step", "--model", self.store, "--scan", self.good1,
                                            "--out", os.path.join(self.store, "next"), "--no-pictures"], 2,
                  "<out>: output folder is inside the input <store>", store=self.store, out=os.path.join(self.store, "next"))
        self.case("step/out_holds_scan", ["step", "--model", self.store, "--scan", self.good1,
                                          "--out", os.path.dirname(self.good1), "--no-pictures"], 2,
                  "<out>: output folder holds the input <input>", input=self.good1, out=os.path.dirname(self.good1))
        base = ["--model", self.store, "--scan", self.good1, "--previous", self.good0, "--no-pictures", "--iterations", "200"]
        locked = self.out("step_locked")
        self.case("step/locked_by_live_run", ["step"] + base + ["--out", locked], 2,
                  "<out>: output folder is in use by another rescan run (pid <holder>", out=locked, lock_live=True)
        stale = self.out("step_stale_lock")
        self.case("step/stale_lock_taken_over", ["step"] + base + ["--out", stale], 0, "", out=stale, lock_dead=True,
                  absent=["<out>/.rescan.lock"])
        debris = self.out("step_debris")
        self.case("step/debris_of_crashed_run_removed", ["step"] + base + ["--out", debris], 0, "", out=debris,
                  debris=["model.tmp-<dead>-0/objects/chair.6.ply", "segmented.ply.tmp-<dead>-1"],
                  absent=["<out>/model.tmp-<dead>-0", "<out>/segmented.ply.tmp-<dead>-1"])
        link = self.out("step_link")
        self.case("step/link_out_of_out", ["step"] + base + ["--out", link], 2,
                  "<out>/model: a symbolic link to <work>/elsewhere, outside the output folder <out>", out=link,
                  link=("model", "elsewhere"))
        blink = self.out("batch_link")
        self.case("batch/link_out_of_out", ["batch", ds, "--out", blink, "--no-pictures"], 2,
                  "<out>/s: a symbolic link to <work>/elsewhere, outside the output folder <out>", out=blink,
                  link=("s", "elsewhere"))
        full = self.out("init_fsize")
        self.case("init/file_size_limit", ["init", self.good0, "--out", full], 1,
                  "<out>: cannot write model store (File too large)", out=full, fsize=20000, absent=["<out>"])
        under_file = os.path.join(self.good0, "store")
        self.case("init/out_under_a_file", ["init", self.good0, "--out", under_file], 2,
                  "<input>: cannot create folder (Not a directory)", input=self.good0)

    # -- datasets: a broken scene fails alone, the report is written, exit 3
    def datasets_(self):
        ok = {"ply": {0: ply_bytes(room()), 1: ply_bytes(room(moved=0.3))}}
        gap = {"ply": {0: ply_bytes(room()), 2: ply_bytes(room(moved=0.3))}}
        cases = {
            "missing_scene": ({"good": ok, "gone": None}, "<dataset>/gone: scene folder is missing"),
            "step_gap": ({"good": ok, "gap": gap}, "<dataset>/gap/gt_segmentation: step 1 is missing"),
            "bad_equivalences": ({"good": ok, "eq": dict(ok, txt={1: "3 4\n"})},
                                 "<dataset>/eq/gt_segmentation/eq_1.txt:1: expected 'base | eq1 eq2 ...'"),
            "escape_in_equivalences": ({"good": ok, "eq": dict(ok, txt={1: "\x1b[2J\x1b]0;owned\x07\n"})},
                                       "<dataset>/eq/gt_segmentation/eq_1.txt:1: expected 'base | eq1 eq2 ...', got "
                                       "'\\x1b[2J\\x1b]0;owned\\x07'"),
            "bad_truth": ({"good": ok, "tr": dict(ok, truth="{ not json")}, "<dataset>/tr/truth.json"),
            "corrupt_scan": ({"good": ok, "cut": {"ply": {0: ply_bytes(room()), 1: ply_bytes(room())[:5000]}}},
                             "<dataset>/cut/gt_segmentation/cut_1.ply"),
            "millimetre_scan": ({"good": ok, "mm": {"ply": {0: ply_bytes(room()), 1: ply_bytes(room(scale=1000.0))}}},
                                "<dataset>/mm/gt_segmentation/mm_1.ply: the scan is 4000 m across"),
            "empty_first_scan": ({"good": ok, "e": {"ply": {0: ply_bytes([]), 1: ply_bytes(room())}}},
                                 "<dataset>/e/gt_segmentation/e_0.ply: the first scan has no points"),
        }
        for name, (scenes, failed) in cases.items():
            ds = self.dataset(name, scenes)
            out = self.out("batch_" + name)
            self.case("batch/" + name, ["batch", ds, "--out", out, "--no-pictures", "--iterations", "200"], 3, "",
                      dataset=ds, out=out, stdout_has=["FAILED: " + failed], exists=["<out>/report.md", "<out>/report.json"])
        I = "<dataset>/"
        ds = self.dataset("no_scene_list", {"s": ok}, scene_list="")
        os.remove(os.path.join(ds, "scene_list.txt"))
        self.case("batch/no_scene_list", ["batch", ds, "--out", self.out("b1")], 2, I + "scene_list.txt: missing", dataset=ds)
        ds = self.dataset("empty_scene_list", {"s": ok}, scene_list="# nothing\n")
        self.case("batch/empty_scene_list", ["batch", ds, "--out", self.out("b2")], 2, I + "scene_list.txt: lists no scenes",
                  dataset=ds)
        ds = self.dataset("escaping_scene", {"s": ok}, scene_list="../s\n")
        self.case("batch/escaping_scene_name", ["batch", ds, "--out", self.out("b3")], 2,
                  I + "scene_list.txt:1: scene name '../s' must be a plain folder name", dataset=ds)
        ds = self.dataset("scene_twice", {"s": ok}, scene_list="s\ns\n")
        self.case("batch/scene_listed_twice", ["batch", ds, "--out", self.out("b4")], 2,
                  I + "scene_list.txt:2: scene 's' is listed twice", dataset=ds)
        ds = self.dataset("bad_classes", {"s": ok})
        with open(os.path.join(ds, "nyu40_classes.txt"), "w") as f:
            f.write("class chair\n")
        self.case("batch/bad_class_table", ["batch", ds, "--out", self.out("b5")], 2,
                  I + "nyu40_classes.txt:1: expected 'class <name> <id>'", dataset=ds)
        ds = self.dataset("unknown_scene", {"s": ok})
        self.case("batch/unknown_scene_option", ["batch", ds, "--scene", "nope", "--out", self.out("b6")], 2,
                  "scene 'nope' is not in <dataset>/scene_list.txt", dataset=ds)

    # -- model stores
    def stores(self):
        def store(name, edit):
            p = os.path.join(self.work, "stores", name)
            shutil.rmtree(p, ignore_errors=True)
            shutil.copytree(self.store, p)
            with open(os.path.join(p, "model.json")) as f:
                j = json.load(f)
            j = edit(j, p)
            if j is not None:
                with open(os.path.join(p, "model.json"), "w") as f:
                    json.dump(j, f)
            return p

        def step(name, p, rc, says):
            self.case("step/store_" + name, ["step", "--model", p, "--scan", self.good1, "--out", self.out("s_" + name),
                                             "--no-pictures"], rc, says, store=p)

        def no_json(j, p):
            os.remove(os.path.join(p, "model.json"))

        step("without_model_json", store("no_json", no_json), 2, "<store>/model.json: missing")

        def garbage(j, p):
            with open(os.path.join(p, "model.json"), "w") as f:
                f.write("{ broken")

        step("invalid_json", store("garbage", garbage), 2, "<store>/model.json: invalid JSON")

        def no_arrangements(j, p):
            j["arrangements"] = []
            return j

        step("without_arrangements", store("no_arr", no_arrangements), 2, "<store>: model store has no arrangement")

        def escape_path(j, p):
            j["objects"][0]["geometry"] = "../../../etc/passwd"
            return j

        step("geometry_outside", store("escape", escape_path), 2,
             "<store>/model.json: objects[0].geometry: geometry path '../../../etc/passwd' contains '..'")

        def negative_class(j, p):
            j["objects"][0]["class"] = -4
            return j

        step("negative_class", store("neg_class", negative_class), 2,
             "<store>/model.json: objects[0].class: value -4 is out of range")

        def huge_uid(j, p):
            old = j["objects"][-1]["uid"]
            j["objects"][-1]["uid"] = 2147483647
            for a in j["arrangements"]:
                for pl in a["placements"]:
                    if pl["uid"] == old:
                        pl["uid"] = 2147483647
            return j

        step("uid_int32_max", store("huge_uid", huge_uid), 2,
             "<store>/model.json: model: object uid 2147483647 is above the largest uid")
        step("missing_folder", os.path.join(self.work, "stores", "nope"), 2, "<store>: model store folder does not exist")

    def usage(self):
        self.case("usage/bad_up", ["info", self.good0, "--up", "w"], 2, "--up: w not in {y,Y,z,Z}")
        self.case("usage/zero_scale", ["info", self.good0, "--scale", "0"], 2, "--scale: Value 0 not in range")
        self.case("usage/unknown_option", ["info", self.good0, "--frobnicate"], 2, "The following argument was not expected")
        self.case("usage/no_command", [], 2, "A subcommand is required")


# ---- running ------------------------------------------------------------------------------------------------


def dead_pid():
    pid = os.fork()
    if pid == 0:
        os._exit(0)
    os.waitpid(pid, 0)
    return pid


def printable(s):
    """The engine's quoting rule (engine/core/text.h) for the paths in expected messages."""
    out = []
    b = s.encode("utf-8", "surrogateescape")
    i = 0
    while i < len(b):
        c = b[i]
        if 0x20 <= c < 0x7F:
            out.append(chr(c))
            i += 1
            continue
        n = 2 if 0xC2 <= c <= 0xDF else 3 if 0xE0 <= c <= 0xEF else 4 if 0xF0 <= c <= 0xF4 else 0
        try:
            ch = b[i:i + n].decode("utf-8") if n else None
        except UnicodeDecodeError:
            ch = None
        if ch and len(ch) == 1 and ord(ch) >= 0xA0:
            out.append(ch)
            i += n
        else:
            out.append("\\x%02x" % c)
            i += 1
    return "".join(out)


def digest(path):
    if not os.path.lexists(path):
        return "missing"  # the run removed an input (a folder replaced by an output)
    h = hashlib.sha256()
    for base, dirs, files in sorted(os.walk(path)) if os.path.isdir(path) else [("", [], [path])]:
        dirs.sort()
        for f in sorted(files):
            with open(os.path.join(base, f), "rb") as fh:
                h.update(f.encode() + fh.read())
    return h.hexdigest()


def run_case(corpus, c, timeout):
    subst = {"<work>": corpus.work}
    for key in ("input", "out", "dataset", "store"):
        if key in c:
            subst["<%s>" % key] = c[key]
    dead = str(dead_pid())
    holder = None
    out = c.get("out")
    if out:
        subst["<dead>"] = dead
        if c.get("lock_live") or c.get("lock_dead") or c.get("debris") or c.get("link"):
            os.makedirs(out, exist_ok=True)
        if c.get("lock_live"):
            holder = open(os.path.join(out, ".rescan.lock"), "w")
            fcntl.flock(holder, fcntl.LOCK_EX | fcntl.LOCK_NB)
            holder.write("%d\n" % os.getpid())
            holder.flush()
            subst["<holder>"] = str(os.getpid())
        if c.get("lock_dead"):
            with open(os.path.join(out, ".rescan.lock"), "w") as f:
                f.write(dead + "\n")
        for d in c.get("debris", []):
            p = os.path.join(out, d.replace("<dead>", dead))
            os.makedirs(os.path.dirname(p), exist_ok=True)
            with open(p, "wb") as f:
                f.write(b"ply\nformat binary_little_endian 1.0\nelement vertex 100\n")
        if c.get("link"):
            name, target = c["link"]
            os.makedirs(os.path.join(corpus.work, target), exist_ok=True)
            os.symlink(os.path.join(corpus.work, target), os.path.join(out, name))
    before = {p: digest(p) for p in c.get("unchanged", [])}

    def limits():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write past the limit fails with EFBIG, as on a full disk
        if c.get("fsize"):
            resource.setrlimit(resource.RLIMIT_FSIZE, (c["fsize"], resource.RLIM_INFINITY))

    env = dict(os.environ, VK_ICD_FILENAMES=os.environ.get("VK_ICD_FILENAMES", ""))
    cmd = [corpus.rescan, "--device", "cpu"] + c["args"]
    try:
        r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=timeout, preexec_fn=limits, env=env)
        rc, so, se = r.returncode, r.stdout.decode("utf-8", "replace"), r.stderr.decode("utf-8", "replace")
    except subprocess.TimeoutExpired:
        rc, so, se = "timeout", "", ""
    finally:
        if holder:
            holder.close()

    def expand(text):
        for k, v in sorted(subst.items(), key=lambda kv: -len(kv[1])):
            text = text.replace(k, printable(v) if k != "<dead>" and k != "<holder>" else v)
        return text

    problems = []
    if rc != c["rc"]:
        problems.append("exit %s, expected %s" % (rc, c["rc"]))
    errors = [l for l in se.splitlines() if l.startswith("rescan: error: ") or l.startswith("rescan: internal error")]
    if c["rc"] in (1, 2):
        if len(errors) != 1:
            problems.append("expected one error line, got %d" % len(errors))
        elif not errors[0][len("rescan: error: "):].startswith(expand(c["says"])):
            problems.append("message %r does not start with %r" % (errors[0], expand(c["says"])))
    elif errors and c["rc"] == 0:
        problems.append("unexpected error %r" % errors[0])
    if any(ord(ch) < 0x20 and ch not in "\n\t" or ch == "\x7f" for ch in se):
        problems.append("raw control bytes on stderr")
    for w in c.get("warns", []):
        n = sum(1 for l in se.splitlines() if expand(w) in l)
        if n != 1:
            problems.append("warning %r printed %d times" % (expand(w), n))
    for s in c.get("stdout_has", []):
        if expand(s) not in so:
            problems.append("stdout lacks %r" % expand(s))
    for p in c.get("exists", []):
        if not os.path.exists(expand(p)):
            problems.append("missing %s" % expand(p))
    for p in c.get("absent", []):
        if os.path.lexists(expand(p)):
            problems.append("left behind %s" % expand(p))
    for p, h in before.items():
        if digest(p) != h:
            problems.append("input changed: %s" % p)
    if "points_out" in c and rc == 0:
        name, n = c["points_out"]
        with open(os.path.join(out, name), "rb") as f:
            head = f.read(4096).split(b"end_header")[0].decode("ascii", "replace")
        if ("element vertex %d\n" % n) not in head:
            problems.append("%s does not hold %d points" % (name, n))
    return problems, se


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("mode", choices=["make", "check"])
    ap.add_argument("--rescan", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--timeout", type=float, default=300.0, help="seconds before a case counts as hung")
    ap.add_argument("--only", default="", help="run only cases whose name contains this")
    a = ap.parse_args()
    corpus = Corpus(a.work, a.rescan).build()
    with open(os.path.join(corpus.work, "cases.json"), "w") as f:
        json.dump({"cases": corpus.cases, "plys": corpus.plys, "datasets": corpus.datasets, "store": corpus.store,
                   "good0": corpus.good0, "good1": corpus.good1}, f, indent=1)
    if a.mode == "make":
        print("%d cases, %d PLY inputs, %d datasets in %s" % (len(corpus.cases), len(corpus.plys), len(corpus.datasets),
                                                             corpus.work))
        return 0
    failed = 0
    for c in corpus.cases:
        if a.only and a.only not in c["name"]:
            continue
        problems, se = run_case(corpus, c, a.timeout)
        if problems:
            failed += 1
            print("FAIL %s: %s\n     %s" % (c["name"], "; ".join(problems), se.strip().replace("\n", "\n     ")))
        else:
            print("ok   %s" % c["name"])
    print("%d of %d hostile-input cases failed" % (failed, len(corpus.cases)))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
