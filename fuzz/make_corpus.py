#!/usr/bin/env python3
"""Writes the PLY seed corpus for fuzz_ply into fuzz/corpus/ply/ (small, valid files of every flavour)."""
import os
import struct

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus", "ply")
XYZ = "property float x\nproperty float y\nproperty float z\n"


def header(fmt, body):
    return ("ply\nformat %s 1.0\ncomment seed\n%send_header\n" % (fmt, body)).encode()


def write(name, data):
    with open(os.path.join(OUT, name), "wb") as f:
        f.write(data)


def reference(endian, fmt):
    body = ("element vertex 3\n" + XYZ + "property float nx\nproperty float ny\nproperty float nz\n"
            "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty float radius\n"
            "property int class_idx\nproperty int instance_idx\n")
    rows = b"".join(struct.pack(endian + "6f3Bfii", i, 0.5 * i, -i, 0, 1, 0, 10 * i, 20, 30, 0.01, i, 1024 if i == 2 else i)
                    for i in range(3))
    return header(fmt, body) + rows


def main():
    os.makedirs(OUT, exist_ok=True)
    write("reference_le.ply", reference("<", "binary_little_endian"))
    write("reference_be.ply", reference(">", "binary_big_endian"))
    write("ascii_cloud.ply", header("ascii", "element vertex 3\n" + XYZ + "property uchar red\nproperty uchar green\n"
                                    "property uchar blue\nproperty int class_idx\nproperty int instance_idx\n")
          + b"0 0 0 255 0 0 1 0\n1.5 -2e-3 +3 0 255 0 2 1024\n-1 1 1 0 0 255 40 7\n")
    quad = ("element vertex 5\n" + XYZ + "element face 3\nproperty list uchar int vertex_indices\n")
    write("ascii_mesh.ply", header("ascii", quad) + b"0 0 0\n1 0 0\n1 1 0\n0 1 0\n-1 0 0\n3 0 1 2\n4 0 1 2 3\n5 0 1 2 3 4\n")
    verts = b"".join(struct.pack("<3f", *v) for v in [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (-1, 0, 0)])
    faces = struct.pack("<B3i", 3, 0, 1, 2) + struct.pack("<B4i", 4, 0, 1, 2, 3) + struct.pack("<B5i", 5, 0, 1, 2, 3, 4)
    write("binary_mesh.ply", header("binary_little_endian", quad) + verts + faces)
    # ScanNet: x y z red green blue alpha, ushort label; uint face indices.
    scannet = ("element vertex 3\n" + XYZ + "property uchar red\nproperty uchar green\nproperty uchar blue\n"
               "property uchar alpha\nproperty ushort label\nelement face 1\nproperty list uchar uint vertex_indices\n")
    rows = b"".join(struct.pack("<3f4BH", i, 0, 1, 1, 2, 3, 255, 5 + i) for i in range(3))
    write("scannet.ply", header("binary_little_endian", scannet) + rows + struct.pack("<B3I", 3, 0, 1, 2))
    # 3RScan: objectId / globalId / NYU40 / Eigen13 / RIO27.
    rscan = ("element vertex 2\n" + XYZ + "property uchar red\nproperty uchar green\nproperty uchar blue\n"
             "property ushort objectId\nproperty ushort globalId\nproperty uchar NYU40\nproperty uchar Eigen13\n"
             "property uchar RIO27\n")
    write("3rscan.ply", header("ascii", rscan) + b"0 0 0 1 2 3 0 10 4 1 2\n1 1 1 4 5 6 17 11 39 3 4\n")
    # Unknown elements with variable-size lists, doubles, every type spelling.
    odd = ("element material 2\nproperty list uchar float params\nproperty uchar id\n"
           "element vertex 2\nproperty double x\nproperty list ushort int8 junk\nproperty int16 y\nproperty uint8 z\n"
           "property char nx\nproperty uchar ny\nproperty short nz\nproperty uint32 label\nproperty float64 radius\n"
           "element face 1\nproperty uchar kind\nproperty list uint8 uint16 vertex_index\n")
    body = struct.pack("<B3fB", 3, 1, 2, 3, 1) + struct.pack("<BB", 0, 2)
    body += struct.pack("<dH", 1.5, 2) + struct.pack("<2b", -1, 1) + struct.pack("<hBbBhId", -3, 200, 0, 1, 0, 3, 0.02)
    body += struct.pack("<dH", -2.0, 0) + struct.pack("<hBbBhId", 7, 0, 1, 0, 0, 4, 0.03)
    body += struct.pack("<BB3H", 1, 3, 0, 1, 1)
    write("unknown_elements.ply", header("binary_little_endian", odd) + body)
    write("crlf_ascii.ply", b"ply\r\nformat ascii 1.0\r\nobj_info x\r\nelement vertex 1\r\n"
          b"property float32 x\r\nproperty float32 y\r\nproperty float32 z\r\nend_header\r\n1 2 3\r\n")


if __name__ == "__main__":
    main()
