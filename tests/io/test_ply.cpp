// Tests for engine/io/ply.cpp and ply_write.cpp: round trips, every PLY type, dataset spellings, z-up,
// meshes, skipping unknown data, and one test per kind of malformed input.
#include "engine/io/ply.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <string>

#include "engine/core/error.h"
#include "tests/support/fixtures.h"

namespace rescan::io {
namespace {

// Little-endian (host) or big-endian byte builder for hand-made binary bodies.
class Bin {
 public:
  explicit Bin(bool big = false) : big_(big) {}
  template <typename T>
  Bin& put(T v) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof v);
    if (big_) std::reverse(b, b + sizeof b);
    s.append(b, sizeof b);
    return *this;
  }
  std::string s;

 private:
  bool big_;
};

std::string header(const std::string& format, const std::string& body) {
  return "ply\nformat " + format + " 1.0\n" + body + "end_header\n";
}
const std::string kXyzFloat = "property float x\nproperty float y\nproperty float z\n";

std::string writeTemp(const std::string& bytes, const std::string& name = "input.ply") {
  static int counter = 0;
  const auto dir = fixtures::freshDir(std::to_string(counter++));
  const std::string path = (dir / name).string();
  std::ofstream(path, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return path;
}

// Reads `bytes` from a file and asserts an IoError whose single-line message starts with the path and
// contains `phrase`.
void expectIoError(const std::string& bytes, const std::string& phrase, const PlyReadParams& params = {}) {
  const std::string path = writeTemp(bytes, "malformed_case.ply");
  try {
    (void)readPly(path, params);
    ADD_FAILURE() << "no IoError; expected one containing \"" << phrase << "\"";
  } catch (const IoError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind(path + ": ", 0), 0u) << m;
    EXPECT_NE(m.find(phrase), std::string::npos) << "message: " << m << "\nexpected phrase: " << phrase;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  }
}

void expectSameCloud(const PointCloud& a, const PointCloud& b) {
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(a.hasNormals(), b.hasNormals());
  ASSERT_EQ(a.hasColors(), b.hasColors());
  ASSERT_EQ(a.hasRadius(), b.hasRadius());
  ASSERT_EQ(a.hasClasses(), b.hasClasses());
  ASSERT_EQ(a.hasInstances(), b.hasInstances());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a.positions[i], b.positions[i]) << "point " << i;
    if (a.hasNormals()) {
      ASSERT_EQ(a.normals[i], b.normals[i]) << "point " << i;
    }
    if (a.hasColors()) {
      ASSERT_EQ(a.colors[i], b.colors[i]) << "point " << i;
    }
    if (a.hasRadius()) {
      ASSERT_EQ(a.radius[i], b.radius[i]) << "point " << i;
    }
    if (a.hasClasses()) {
      ASSERT_EQ(a.class_id[i], b.class_id[i]) << "point " << i;
    }
    if (a.hasInstances()) {
      ASSERT_EQ(a.instance_id[i], b.instance_id[i]) << "point " << i;
    }
  }
}

const PlyFormat kFormats[] = {PlyFormat::kAscii, PlyFormat::kBinaryLittleEndian, PlyFormat::kBinaryBigEndian};

// ---- round trips ----------------------------------------------------------------------------------------

TEST(PlyRoundTrip, EveryAttributeInEveryFormat) {
  PointCloud c = fixtures::randomCloud(2000, 7);
  c.positions[3] = Vec3f(1e-30f, -0.f, 3.4e38f);  // extremes still round-trip
  c.positions[4] = Vec3f(std::numeric_limits<float>::denorm_min(), 1.f / 3.f, -123456.789f);
  c.class_id[5] = -7;
  c.class_id[6] = std::numeric_limits<std::int32_t>::max();
  c.instance_id[7] = 1023;
  c.instance_id[8] = 1025;
  for (PlyFormat f : kFormats) {
    SCOPED_TRACE(static_cast<int>(f));
    const std::string bytes = serializePly(c, {.format = f});
    const PlyData d = parsePly(bytes, "mem.ply");
    EXPECT_EQ(d.header.format, f);
    EXPECT_FALSE(d.has_faces());
    expectSameCloud(c, d.mesh.vertices);
  }
}

TEST(PlyRoundTrip, ReferenceLayoutIsExact) {
  PointCloud c = fixtures::randomCloud(3, 1);
  const std::string bytes = serializePly(c);
  const PlyHeader h = parsePlyHeader(bytes, "ref.ply");
  EXPECT_EQ(h.format, PlyFormat::kBinaryLittleEndian);
  ASSERT_EQ(h.elements.size(), 1u);
  const char* names[] = {"x", "y", "z", "nx", "ny", "nz", "red", "green", "blue", "radius", "class_idx", "instance_idx"};
  const char* types[] = {"float", "float", "float", "float", "float", "float",
                         "uchar", "uchar", "uchar", "float", "int",   "int"};
  ASSERT_EQ(h.elements[0].properties.size(), 12u);
  for (std::size_t i = 0; i < 12; ++i) {
    EXPECT_EQ(h.elements[0].properties[i].name, names[i]);
    EXPECT_EQ(h.elements[0].properties[i].type, types[i]);
  }
  EXPECT_EQ(bytes.size(), h.data_offset + 3 * 39);
}

TEST(PlyRoundTrip, AbsentAttributesGetReferenceDefaults) {
  PointCloud c;
  c.positions = {Vec3f(1, 2, 3), Vec3f(-1, 0.5f, 2)};
  const PlyData d = parsePly(serializePly(c), "defaults.ply");
  const PointCloud& r = d.mesh.vertices;
  ASSERT_EQ(r.size(), 2u);
  ASSERT_TRUE(r.hasNormals() && r.hasColors() && r.hasRadius() && r.hasClasses() && r.hasInstances());
  EXPECT_EQ(r.normals[1], Vec3f::Zero());
  EXPECT_EQ(r.colors[0], (Rgb{128, 128, 128}));
  EXPECT_EQ(r.radius[0], 0.f);
  EXPECT_EQ(r.class_id[1], 0);
  EXPECT_EQ(r.instance_id[0], kNoInstance);
  // kNoInstance is stored as 1024 in the file.
  const std::string bytes = serializePly(c);
  std::int32_t stored = 0;
  std::memcpy(&stored, bytes.data() + bytes.size() - 4, 4);
  EXPECT_EQ(stored, kPlyNoInstance);
}

TEST(PlyRoundTrip, OnlyPresentAttributesWhenNotReference) {
  PointCloud c;
  c.positions = {Vec3f(1, 2, 3), Vec3f(4, 5, 6)};
  c.class_id = {3, 40};
  for (PlyFormat f : kFormats) {
    const std::string bytes = serializePly(c, {.format = f, .reference_layout = false});
    const PlyData d = parsePly(bytes, "sparse.ply");
    EXPECT_EQ(d.header.elements[0].properties.size(), 4u);
    expectSameCloud(c, d.mesh.vertices);
  }
}

TEST(PlyRoundTrip, MeshInEveryFormat) {
  TriangleMesh m = fixtures::boxMesh(Vec3f(0, 0, 0), Vec3f(1, 2, 3));
  for (PlyFormat f : kFormats) {
    const PlyData d = parsePly(serializePly(m, {.format = f}), "mesh.ply");
    ASSERT_TRUE(d.has_faces());
    EXPECT_EQ(d.mesh.faces, m.faces);
    EXPECT_EQ(d.mesh.vertices.positions, m.vertices.positions);
  }
}

TEST(PlyRoundTrip, FilesAndReadPointCloud) {
  const auto dir = fixtures::freshDir();
  const PointCloud c = fixtures::randomCloud(100, 3);
  const std::string path = (dir / "sub" / "cloud.ply").string();
  writePly(path, c);
  expectSameCloud(c, readPointCloud(path));
  // Nothing but the file itself is left in the folder (atomic write cleaned up its temporary).
  std::size_t entries = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir / "sub")) ++entries;
  EXPECT_EQ(entries, 1u);

  const std::string mesh_path = (dir / "mesh.ply").string();
  writePly(mesh_path, fixtures::boxMesh(Vec3f(0, 0, 0), Vec3f(1, 1, 1)));
  EXPECT_EQ(readPly(mesh_path).mesh.faces.size(), 12u);
  try {
    (void)readPointCloud(mesh_path);
    ADD_FAILURE() << "mesh accepted as a point cloud";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(mesh_path + ": "), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("mesh"), std::string::npos);
  }
}

TEST(PlyRoundTrip, ZUp) {
  PointCloud c = fixtures::randomCloud(200, 11);
  for (PlyFormat f : kFormats) {
    const std::string bytes = serializePly(c, {.format = f, .frame = {.z_up = true}});
    // Read back with z_up: the original Y-up cloud.
    const PlyData yup = parsePly(bytes, "zup.ply", {.frame = {.z_up = true}});
    ASSERT_EQ(yup.mesh.vertices.size(), c.size());
    for (std::size_t i = 0; i < c.size(); ++i) {
      EXPECT_EQ(yup.mesh.vertices.positions[i], c.positions[i]);
      EXPECT_EQ(yup.mesh.vertices.normals[i], c.normals[i]);
    }
    // Read without: the file holds Z-up coordinates, (x, y, z) in Y-up is (x, -z, y) in Z-up.
    const PlyData raw = parsePly(bytes, "zup.ply");
    const Vec3f p = c.positions[0];
    EXPECT_EQ(raw.mesh.vertices.positions[0], Vec3f(p.x(), -p.z(), p.y()));
  }
}

TEST(PlyRead, ZUpMapsToYUp) {
  const std::string text = header("ascii", "element vertex 1\n" + kXyzFloat +
                                               "property float nx\nproperty float ny\nproperty float nz\n") +
                           "1 2 3 0 0 1\n";
  const PlyData d = parsePly(text, "zup.ply", {.frame = {.z_up = true}});
  EXPECT_EQ(d.mesh.vertices.positions[0], Vec3f(1, 3, -2));
  EXPECT_EQ(d.mesh.vertices.normals[0], Vec3f(0, 1, 0));  // Z-up's up is Y-up's up
}

TEST(PlyRead, ScaleToMetresAndBack) {
  const std::string text = header("ascii", "element vertex 1\n" + kXyzFloat + "property float radius\n") +
                           "1000 2000 3000 20\n";
  // Millimetres, Z-up: rotated, then scaled (positions and radii).
  const PlyData d = parsePly(text, "mm.ply", {.frame = {.z_up = true, .scale = 0.001}});
  EXPECT_NEAR(d.mesh.vertices.positions[0].x(), 1.f, 1e-6f);
  EXPECT_NEAR(d.mesh.vertices.positions[0].y(), 3.f, 1e-6f);
  EXPECT_NEAR(d.mesh.vertices.positions[0].z(), -2.f, 1e-6f);
  EXPECT_NEAR(d.mesh.vertices.radius[0], 0.02f, 1e-8f);
  // Written in the same frame: the file's numbers again.
  const std::string back = serializePly(d.mesh.vertices, {.format = PlyFormat::kAscii, .frame = {.z_up = true, .scale = 0.001}});
  const PlyData raw = parsePly(back, "back.ply");
  EXPECT_NEAR(raw.mesh.vertices.positions[0].x(), 1000.f, 1e-2f);
  EXPECT_NEAR(raw.mesh.vertices.positions[0].y(), 2000.f, 1e-2f);
  EXPECT_NEAR(raw.mesh.vertices.positions[0].z(), 3000.f, 1e-2f);
  EXPECT_NEAR(raw.mesh.vertices.radius[0], 20.f, 1e-4f);
  EXPECT_THROW(parsePly(text, "mm.ply", {.frame = {.scale = 0.0}}), InvalidArgument);
  EXPECT_THROW(serializePly(d.mesh.vertices, {.frame = {.scale = -1.0}}), InvalidArgument);
}

// ---- types and spellings ----------------------------------------------------------------------------------

struct TypeCase {
  const char* name;
  double value;  // representable in the type
};

template <typename T>
void putAs(Bin& b, double v) {
  b.put(static_cast<T>(v));
}

void putTyped(Bin& b, const std::string& type, double v) {
  if (type == "char" || type == "int8") putAs<std::int8_t>(b, v);
  else if (type == "uchar" || type == "uint8") putAs<std::uint8_t>(b, v);
  else if (type == "short" || type == "int16") putAs<std::int16_t>(b, v);
  else if (type == "ushort" || type == "uint16") putAs<std::uint16_t>(b, v);
  else if (type == "int" || type == "int32") putAs<std::int32_t>(b, v);
  else if (type == "uint" || type == "uint32") putAs<std::uint32_t>(b, v);
  else if (type == "float" || type == "float32") putAs<float>(b, v);
  else if (type == "double" || type == "float64") putAs<double>(b, v);
  else ADD_FAILURE() << type;
}

TEST(PlyRead, EveryNumericTypeInEveryFormat) {
  const TypeCase cases[] = {{"char", -100},   {"int8", 127},         {"uchar", 255},       {"uint8", 200},
                            {"short", -30000}, {"int16", 32767},      {"ushort", 65535},    {"uint16", 40000},
                            {"int", -2000000000}, {"int32", 123456},  {"uint", 4000000000.0}, {"uint32", 7},
                            {"float", 0.15625}, {"float32", -2.5e7},  {"double", 0.1},      {"float64", -1e-3}};
  for (const TypeCase& tc : cases) {
    for (PlyFormat f : kFormats) {
      SCOPED_TRACE(std::string(tc.name) + " format " + std::to_string(static_cast<int>(f)));
      const std::string t = tc.name;
      const std::string hdr_body = "element vertex 2\nproperty " + t + " x\nproperty " + t + " y\nproperty " + t + " z\n";
      std::string bytes;
      if (f == PlyFormat::kAscii) {
        char buf[64];
        std::snprintf(buf, sizeof buf, "%.17g", tc.value);
        bytes = header("ascii", hdr_body) + buf + " 0 " + buf + "\n1 " + buf + " 1\n";
      } else {
        const bool big = f == PlyFormat::kBinaryBigEndian;
        Bin b(big);
        for (double v : {tc.value, 0.0, tc.value, 1.0, tc.value, 1.0}) putTyped(b, t, v);
        bytes = header(big ? "binary_big_endian" : "binary_little_endian", hdr_body) + b.s;
      }
      const PlyData d = parsePly(bytes, "types.ply");
      ASSERT_EQ(d.mesh.vertices.size(), 2u);
      const float expect = static_cast<float>(tc.value);
      EXPECT_EQ(d.mesh.vertices.positions[0], Vec3f(expect, 0, expect));
      EXPECT_EQ(d.mesh.vertices.positions[1], Vec3f(1, expect, 1));
    }
  }
}

TEST(PlyRead, MixedTypesCastOnRead) {
  // double x, int16 y, uint8 z, ushort label, uint8 objectId, float radius, ushort colours.
  const std::string body =
      "element vertex 2\nproperty double x\nproperty int16 y\nproperty uint8 z\nproperty ushort red\n"
      "property ushort green\nproperty ushort blue\nproperty float radius\nproperty ushort label\n"
      "property uint8 objectId\n";
  Bin b;
  b.put(1.25).put<std::int16_t>(-3).put<std::uint8_t>(200).put<std::uint16_t>(255).put<std::uint16_t>(0)
      .put<std::uint16_t>(17).put(0.5f).put<std::uint16_t>(39).put<std::uint8_t>(0);
  b.put(-1e5).put<std::int16_t>(32767).put<std::uint8_t>(0).put<std::uint16_t>(1).put<std::uint16_t>(2)
      .put<std::uint16_t>(3).put(0.25f).put<std::uint16_t>(65535).put<std::uint8_t>(255);
  const PlyData d = parsePly(header("binary_little_endian", body) + b.s, "mixed.ply");
  const PointCloud& c = d.mesh.vertices;
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c.positions[0], Vec3f(1.25f, -3, 200));
  EXPECT_EQ(c.positions[1], Vec3f(-1e5f, 32767, 0));
  EXPECT_EQ(c.colors[0], (Rgb{255, 0, 17}));
  EXPECT_EQ(c.colors[1], (Rgb{1, 2, 3}));
  EXPECT_EQ(c.radius[1], 0.25f);
  EXPECT_EQ(c.class_id, (std::vector<std::int32_t>{39, 65535}));
  EXPECT_EQ(c.instance_id, (std::vector<std::int32_t>{kNoInstance, 255}));  // objectId 0 = none
  EXPECT_FALSE(c.hasNormals());
}

TEST(PlyRead, BigEndianHandBuilt) {
  const std::string body =
      "element vertex 2\nproperty double x\nproperty float y\nproperty int z\nproperty float nx\n"
      "property float ny\nproperty float nz\nproperty uint class_idx\nproperty short instance_idx\n";
  Bin b(true);
  b.put(0.1).put(2.5f).put<std::int32_t>(-7).put(0.f).put(1.f).put(0.f).put<std::uint32_t>(12).put<std::int16_t>(1024);
  b.put(-3.0).put(-0.5f).put<std::int32_t>(70000).put(1.f).put(0.f).put(0.f).put<std::uint32_t>(0).put<std::int16_t>(9);
  const PlyData d = parsePly(header("binary_big_endian", body) + b.s, "be.ply");
  const PointCloud& c = d.mesh.vertices;
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c.positions[0], Vec3f(0.1f, 2.5f, -7));
  EXPECT_EQ(c.positions[1], Vec3f(-3, -0.5f, 70000));
  EXPECT_EQ(c.normals[0], Vec3f(0, 1, 0));
  EXPECT_EQ(c.class_id, (std::vector<std::int32_t>{12, 0}));
  EXPECT_EQ(c.instance_id, (std::vector<std::int32_t>{kNoInstance, 9}));
}

TEST(PlyRead, ScanNetSpelling) {
  // ScanNet *_vh_clean_2.labels.ply: x y z red green blue alpha label, plus a face element.
  const std::string body =
      "element vertex 3\n" + kXyzFloat +
      "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty uchar alpha\nproperty ushort label\n"
      "element face 1\nproperty list uchar uint vertex_indices\n";
  Bin b;
  for (int i = 0; i < 3; ++i)
    b.put(float(i)).put(0.f).put(1.f).put<std::uint8_t>(10).put<std::uint8_t>(20).put<std::uint8_t>(30)
        .put<std::uint8_t>(255).put<std::uint16_t>(static_cast<std::uint16_t>(5 + i));
  b.put<std::uint8_t>(3).put<std::uint32_t>(0).put<std::uint32_t>(1).put<std::uint32_t>(2);
  const PlyData d = parsePly(header("binary_little_endian", "comment VCGLIB generated\n" + body) + b.s, "scannet.ply");
  EXPECT_EQ(d.mesh.vertices.class_id, (std::vector<std::int32_t>{5, 6, 7}));
  EXPECT_FALSE(d.mesh.vertices.hasInstances());
  EXPECT_EQ(d.mesh.vertices.colors[2], (Rgb{10, 20, 30}));
  ASSERT_EQ(d.mesh.faces.size(), 1u);
  EXPECT_EQ(d.mesh.faces[0], (std::array<std::uint32_t, 3>{0, 1, 2}));
  ASSERT_EQ(d.header.comments.size(), 1u);
  EXPECT_EQ(d.header.comments[0], "VCGLIB generated");
}

TEST(PlyRead, ThreeRScanSpelling) {
  // 3RScan labels.instances.annotated.v2.ply: x y z red green blue objectId globalId NYU40 Eigen13 RIO27.
  const std::string body = "element vertex 2\n" + kXyzFloat +
                           "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty ushort objectId\n"
                           "property ushort globalId\nproperty uchar NYU40\nproperty uchar Eigen13\nproperty uchar RIO27\n";
  const std::string text = header("ascii", body) + "0 0 0 1 2 3 0 10 4 1 2\n1 1 1 4 5 6 17 11 39 3 4\n";
  const PlyData d = parsePly(text, "3rscan.ply", {.require_labels = true});
  EXPECT_EQ(d.mesh.vertices.class_id, (std::vector<std::int32_t>{4, 39}));
  EXPECT_EQ(d.mesh.vertices.instance_id, (std::vector<std::int32_t>{kNoInstance, 17}));
  EXPECT_EQ(d.mesh.vertices.colors[1], (Rgb{4, 5, 6}));
}

TEST(PlyRead, InstanceSpellingAndConventions) {
  const std::string text = header("ascii", "element vertex 4\n" + kXyzFloat + "property int instance\n") +
                           "0 0 0 0\n0 0 0 3\n0 0 0 1024\n0 0 0 -1\n";
  EXPECT_EQ(parsePly(text, "inst.ply").mesh.vertices.instance_id,
            (std::vector<std::int32_t>{kNoInstance, 3, 1024, -1}));
  const std::string rescan = header("ascii", "element vertex 4\n" + kXyzFloat + "property int instance_idx\n") +
                             "0 0 0 0\n0 0 0 3\n0 0 0 1024\n0 0 0 -5\n";
  EXPECT_EQ(parsePly(rescan, "inst.ply").mesh.vertices.instance_id,
            (std::vector<std::int32_t>{0, 3, kNoInstance, kNoInstance}));
}

TEST(PlyRead, ColourSpellings) {
  for (const char* prefix : {"", "diffuse_"}) {
    const std::string p = prefix;
    const std::string names = p.empty() ? "r g b" : "diffuse_red diffuse_green diffuse_blue";
    std::string body = "element vertex 1\n" + kXyzFloat;
    std::string n1, n2, n3;
    if (p.empty()) n1 = "r", n2 = "g", n3 = "b";
    else n1 = p + "red", n2 = p + "green", n3 = p + "blue";
    body += "property uchar " + n1 + "\nproperty uchar " + n2 + "\nproperty uchar " + n3 + "\n";
    const PlyData d = parsePly(header("ascii", body) + "0 0 0 7 8 9\n", "colours.ply");
    ASSERT_TRUE(d.mesh.vertices.hasColors()) << names;
    EXPECT_EQ(d.mesh.vertices.colors[0], (Rgb{7, 8, 9})) << names;
  }
}

TEST(PlyRead, RequireLabels) {
  const std::string text = header("ascii", "element vertex 1\n" + kXyzFloat + "property int class_idx\n") + "0 0 0 1\n";
  EXPECT_NO_THROW(parsePly(text, "labels.ply"));
  expectIoError(text, "no instance property", {.require_labels = true});
  const std::string none = header("ascii", "element vertex 1\n" + kXyzFloat) + "0 0 0\n";
  expectIoError(none, "no class property", {.require_labels = true});
}

// ---- faces and unknown data -------------------------------------------------------------------------------

TEST(PlyRead, PolygonsAreTriangulatedAsFans) {
  const std::string body = "element vertex 5\n" + kXyzFloat + "element face 3\nproperty list uchar int vertex_index\n";
  const std::string text = header("ascii", body) + "0 0 0\n1 0 0\n1 1 0\n0 1 0\n-1 0.5 0\n3 0 1 2\n4 0 1 2 3\n5 0 1 2 3 4\n";
  const PlyData d = parsePly(text, "quads.ply");
  using F = std::array<std::uint32_t, 3>;
  EXPECT_EQ(d.mesh.faces, (std::vector<F>{{0, 1, 2}, {0, 1, 2}, {0, 2, 3}, {0, 1, 2}, {0, 2, 3}, {0, 3, 4}}));
}

TEST(PlyRead, SkipsUnknownElementsAndListProperties) {
  // Unknown elements (with variable-size lists) before and after the vertex element, an unknown list in
  // the vertex element itself, and extra face properties.
  const std::string body =
      "element material 2\nproperty list uchar float params\nproperty uchar id\n"
      "element vertex 3\nproperty float x\nproperty list ushort double junk\nproperty float y\nproperty float z\n"
      "property int flags\n"
      "element face 2\nproperty uchar kind\nproperty list uchar int vertex_indices\nproperty list int float texcoord\n"
      "element edge 1\nproperty int vertex1\nproperty int vertex2\n";
  for (bool big : {false, true}) {
    Bin b(big);
    b.put<std::uint8_t>(3).put(1.f).put(2.f).put(3.f).put<std::uint8_t>(1);  // material 0
    b.put<std::uint8_t>(0).put<std::uint8_t>(2);                              // material 1 (empty list)
    for (int i = 0; i < 3; ++i) {
      b.put(float(i)).put<std::uint16_t>(static_cast<std::uint16_t>(i));
      for (int k = 0; k < i; ++k) b.put(double(k));
      b.put(float(10 + i)).put(float(20 + i)).put<std::int32_t>(-1);
    }
    b.put<std::uint8_t>(9).put<std::uint8_t>(3).put<std::int32_t>(0).put<std::int32_t>(1).put<std::int32_t>(2)
        .put<std::int32_t>(2).put(0.5f).put(0.25f);
    b.put<std::uint8_t>(9).put<std::uint8_t>(3).put<std::int32_t>(2).put<std::int32_t>(1).put<std::int32_t>(0)
        .put<std::int32_t>(0);
    b.put<std::int32_t>(0).put<std::int32_t>(1);
    const PlyData d = parsePly(header(big ? "binary_big_endian" : "binary_little_endian", body) + b.s, "skip.ply");
    ASSERT_EQ(d.mesh.vertices.size(), 3u);
    EXPECT_EQ(d.mesh.vertices.positions[2], Vec3f(2, 12, 22));
    ASSERT_EQ(d.mesh.faces.size(), 2u);
    EXPECT_EQ(d.mesh.faces[1], (std::array<std::uint32_t, 3>{2, 1, 0}));
    EXPECT_EQ(d.header.elements.size(), 4u);
  }
  const std::string text = header("ascii", body) +
                           "3 1 2 3 1\n0 2\n0 0 10 20 -1\n1 1 0 11 21 -1\n2 2 0 1 12 22 -1\n"
                           "9 3 0 1 2 2 0.5 0.25\n9 3 2 1 0 0\n0 1\n";
  const PlyData d = parsePly(text, "skip.ply");
  EXPECT_EQ(d.mesh.vertices.positions[1], Vec3f(1, 11, 21));
  EXPECT_EQ(d.mesh.faces.size(), 2u);
}

TEST(PlyRead, HeaderDetails) {
  const std::string text = "ply\r\nformat ascii 1.0\r\ncomment first\r\nobj_info scanner 1\r\n"
                           "element vertex 1\r\nproperty float32 x\r\nproperty float32 y\r\nproperty float32 z\r\n"
                           "end_header\r\n  +1.5\t-2e-1 .5 \r\n\r\n";
  const PlyData d = parsePly(text, "crlf.ply");
  EXPECT_EQ(d.header.comments, (std::vector<std::string>{"first"}));
  EXPECT_EQ(d.mesh.vertices.positions[0], Vec3f(1.5f, -0.2f, 0.5f));
  ASSERT_NE(d.header.find("vertex"), nullptr);
  EXPECT_EQ(d.header.find("face"), nullptr);
  EXPECT_EQ(d.header.data_offset, text.find("  +1.5"));
  // An empty vertex element is a valid, empty cloud.
  EXPECT_TRUE(parsePly(header("binary_little_endian", "element vertex 0\n" + kXyzFloat), "empty.ply").mesh.vertices.empty());
}

TEST(PlyRead, TinyAsciiFloatsUnderflowToZero) {
  const std::string text = header("ascii", "element vertex 1\n" + kXyzFloat) + "1e-60 -1e-50 1e-45\n";
  const PlyData d = parsePly(text, "tiny.ply");
  EXPECT_EQ(d.mesh.vertices.positions[0].x(), 0.f);
  EXPECT_EQ(d.mesh.vertices.positions[0].y(), -0.f);
  EXPECT_GT(d.mesh.vertices.positions[0].z(), 0.f);  // the smallest subnormal
}

// ---- writer errors ----------------------------------------------------------------------------------------

TEST(PlyWrite, RejectsWhatCannotBeReadBack) {
  PointCloud c = fixtures::randomCloud(4, 2);
  c.positions[2].y() = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(serializePly(c), InvalidArgument);
  c = fixtures::randomCloud(4, 2);
  c.normals[1].x() = std::numeric_limits<float>::infinity();
  EXPECT_THROW(serializePly(c), InvalidArgument);
  c = fixtures::randomCloud(4, 2);
  c.instance_id[0] = kPlyNoInstance;
  EXPECT_THROW(serializePly(c), InvalidArgument);
  c.instance_id[0] = -3;
  EXPECT_THROW(serializePly(c), InvalidArgument);
  c = fixtures::randomCloud(4, 2);
  c.class_id.pop_back();
  EXPECT_THROW(serializePly(c), InvalidArgument);
  TriangleMesh m = fixtures::boxMesh(Vec3f(0, 0, 0), Vec3f(1, 1, 1));
  m.faces[0][1] = 100;
  EXPECT_THROW(serializePly(m), InvalidArgument);

  const auto dir = fixtures::freshDir();
  const std::string path = (dir / "bad.ply").string();
  c = fixtures::randomCloud(4, 2);
  c.positions[0].x() = std::numeric_limits<float>::infinity();
  try {
    writePly(path, c);
    ADD_FAILURE() << "non-finite coordinate written";
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(std::string(e.what()).rfind(path, 0), 0u) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(path));
}

// ---- label property names (PlyLabelNames) ----------------------------------------------------------------

TEST(PlyLabelNames, ReaderReportsTheNamesItRead) {
  const std::string scannet = header("ascii", "element vertex 1\n" + kXyzFloat + "property ushort label\n") + "0 0 0 5\n";
  const PlyData a = parsePly(scannet, "scannet.ply");
  EXPECT_EQ(a.label_names.class_property, "label");
  EXPECT_EQ(a.label_names.instance_property, "");  // absent
  EXPECT_EQ(labelNamesOrDefault(a.label_names).instance_property, "instance_idx");
  EXPECT_EQ(labelNamesOrDefault(a.label_names).class_property, "label");
  const std::string rio = header("ascii", "element vertex 1\n" + kXyzFloat + "property int objectId\nproperty int NYU40\n") +
                          "0 0 0 3 7\n";
  const PlyData b = parsePly(rio, "3rscan.ply");
  EXPECT_EQ(b.label_names.class_property, "NYU40");
  EXPECT_EQ(b.label_names.instance_property, "objectId");
  const PlyData c = parsePly(serializePly(fixtures::randomCloud(3, 1)), "engine.ply");
  EXPECT_EQ(c.label_names.class_property, "class_idx");
  EXPECT_EQ(c.label_names.instance_property, "instance_idx");
}

TEST(PlyLabelNames, InputNamesRoundTripWithTheirInstanceConvention) {
  // label / objectId as ScanNet and 3RScan write them: objectId 0 is no instance.
  const std::string text = header("ascii", "element vertex 4\n" + kXyzFloat + "property ushort label\nproperty ushort objectId\n") +
                           "0 0 0 5 0\n1 0 0 6 3\n0 1 0 7 1024\n0 0 1 0 17\n";
  const PlyData in = parsePly(text, "in.ply");
  ASSERT_EQ(in.mesh.vertices.instance_id, (std::vector<std::int32_t>{kNoInstance, 3, 1024, 17}));
  for (const PlyFormat f : kFormats) {
    const std::string bytes = serializePly(in.mesh.vertices, {.format = f, .label_names = in.label_names});
    const std::string head = bytes.substr(0, bytes.find("end_header"));
    EXPECT_NE(head.find("property int label\n"), std::string::npos) << head;
    EXPECT_NE(head.find("property int objectId\n"), std::string::npos) << head;
    EXPECT_EQ(head.find("class_idx"), std::string::npos) << head;
    EXPECT_EQ(head.find("instance_idx"), std::string::npos) << head;
    const PlyData back = parsePly(bytes, "back.ply");
    EXPECT_EQ(back.label_names.class_property, "label");
    EXPECT_EQ(back.label_names.instance_property, "objectId");
    EXPECT_EQ(back.mesh.vertices.positions, in.mesh.vertices.positions);
    EXPECT_EQ(back.mesh.vertices.class_id, in.mesh.vertices.class_id);
    EXPECT_EQ(back.mesh.vertices.instance_id, in.mesh.vertices.instance_id);
  }
  // No instance is written as 0 under objectId (the reader's convention, inverted), as 1024 under instance_idx.
  const std::string ascii = serializePly(in.mesh.vertices, {.format = PlyFormat::kAscii, .label_names = in.label_names});
  EXPECT_NE(ascii.find("\n0 0 0 0 0 0 128 128 128 0 5 0\n"), std::string::npos) << ascii;
  PointCloud as_engine = in.mesh.vertices;
  as_engine.instance_id[2] = 9;  // objectId 1024 is an instance; as instance_idx it would mean none (refused)
  EXPECT_THROW(serializePly(in.mesh.vertices), InvalidArgument);
  const std::string engine = serializePly(as_engine, {.format = PlyFormat::kAscii});
  EXPECT_NE(engine.find("\n0 0 0 0 0 0 128 128 128 0 5 1024\n"), std::string::npos) << engine;
  // The reference layout's absent instances too.
  PointCloud unlabelled;
  unlabelled.positions = {Vec3f(0, 0, 0)};
  const std::string none = serializePly(unlabelled, {.format = PlyFormat::kAscii, .label_names = {"NYU40", "instance"}});
  EXPECT_NE(none.find("\n0 0 0 0 0 0 128 128 128 0 0 0\n"), std::string::npos) << none;
}

TEST(PlyLabelNames, WriterRefusesWhatTheReaderWouldNotGiveBack) {
  PointCloud c = fixtures::randomCloud(4, 2);
  c.instance_id = {0, 1, 2, kNoInstance};
  EXPECT_NO_THROW(serializePly(c));  // instance_idx 0 is an instance
  EXPECT_THROW(serializePly(c, {.label_names = {"label", "objectId"}}), InvalidArgument);  // objectId 0 = none
  c.instance_id[0] = kPlyNoInstance;
  EXPECT_NO_THROW(serializePly(c, {.label_names = {"label", "objectId"}}));  // 1024 is an objectId like any other
  EXPECT_THROW(serializePly(c), InvalidArgument);
  c.instance_id[0] = 5;
  EXPECT_THROW(serializePly(c, {.label_names = {"semantic", "instance_idx"}}), InvalidArgument);
  EXPECT_THROW(serializePly(c, {.label_names = {"class_idx", "object"}}), InvalidArgument);
}

// ---- malformed input: one test per case -------------------------------------------------------------------

const std::string kOneVertexAscii = header("ascii", "element vertex 1\n" + kXyzFloat) + "1 2 3\n";

TEST(PlyMalformed, EmptyFile) { expectIoError("", "empty file"); }
TEST(PlyMalformed, MissingMagic) {
  expectIoError("plx\nformat ascii 1.0\n", "missing 'ply' magic");
  expectIoError("PK\x03\x04 zip", "missing 'ply' magic");
  expectIoError("plyformat ascii 1.0\n", "missing 'ply' magic");
}
TEST(PlyMalformed, BadFormatLine) {
  expectIoError("ply\nformat ascii\nend_header\n", "bad format line");
  expectIoError("ply\nformat binary 1.0\nend_header\n", "unknown format 'binary'");
  expectIoError("ply\nformat ascii 2.0\nend_header\n", "unsupported format version");
  expectIoError("ply\nformat ascii 1.0\nformat ascii 1.0\nend_header\n", "duplicate format line");
  expectIoError("ply\nelement vertex 1\nend_header\n", "element before the format line");
  expectIoError("ply\ncomment no format\nend_header\n", "no format line");
}
TEST(PlyMalformed, UnknownType) {
  expectIoError(header("ascii", "element vertex 1\nproperty flaot x\n"), "unknown property type 'flaot'");
  expectIoError(header("ascii", "element vertex 1\nproperty list uchar int128 x\n"), "unknown property type 'int128'");
  expectIoError(header("ascii", "element face 1\nproperty list float int vertex_indices\n"), "not an integer type");
}
TEST(PlyMalformed, PropertyBeforeElement) {
  expectIoError(header("ascii", "property float x\nelement vertex 1\n"), "property before any element");
}
TEST(PlyMalformed, BadHeaderLines) {
  expectIoError(header("ascii", "element vertex\n"), "bad element line");
  expectIoError(header("ascii", "element vertex -5\n"), "bad element count '-5'");
  expectIoError(header("ascii", "element vertex 99999999999999999999999\n"), "bad element count");
  expectIoError(header("ascii", "element vertex 1\nproperty float\n"), "bad property line");
  expectIoError(header("ascii", "element vertex 1\nmystery 1\n"), "unknown header keyword 'mystery'");
  expectIoError(header("ascii", "element vertex 1\nelement vertex 2\n"), "duplicate element 'vertex'");
}
TEST(PlyMalformed, NoEndHeader) {
  expectIoError("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n", "no end_header");
  expectIoError("ply\nformat ascii 1.0\nend_header extra\n", "bad end_header line");
}
TEST(PlyMalformed, NoVertexElement) {
  expectIoError(header("ascii", "element point 1\n" + kXyzFloat) + "1 2 3\n", "no vertex element");
}
TEST(PlyMalformed, MissingCoordinate) {
  expectIoError(header("ascii", "element vertex 1\nproperty float x\nproperty float y\n") + "1 2\n", "no 'z' property");
  expectIoError(header("ascii", "element vertex 1\nproperty list uchar float x\nproperty float y\nproperty float z\n") +
                    "1 1 2 3\n",
                "'x' is a list");
}
TEST(PlyMalformed, PartialNormalsOrColours) {
  expectIoError(header("ascii", "element vertex 1\n" + kXyzFloat + "property float nx\n") + "1 2 3 0\n",
                "only some of the normal properties");
  expectIoError(header("ascii", "element vertex 1\n" + kXyzFloat + "property uchar red\nproperty uchar blue\n") +
                    "1 2 3 0 0\n",
                "only some of the colour properties");
}
TEST(PlyMalformed, DuplicateProperty) {
  expectIoError(header("ascii", "element vertex 1\n" + kXyzFloat + "property float x\n"),
                "duplicate property 'x' in element 'vertex'");
}
// The header parser is linear in the header: names are checked in hash sets and the counts are capped,
// so 200 000 property lines fail at the cap at once instead of taking quadratic time.
TEST(PlyMalformed, TooManyPropertiesOrElements) {
  std::string props;
  for (int i = 0; i < 200000; ++i) props += "property float p" + std::to_string(i) + "\n";
  expectIoError(header("ascii", "element vertex 1\n" + props), "has more than 1024 properties");
  std::string elements;
  for (int i = 0; i < 300; ++i) elements += "element e" + std::to_string(i) + " 0\n";
  expectIoError(header("ascii", elements), "more than 256 elements");
  // Many properties below the cap and many elements below the cap still parse.
  std::string many;
  for (int i = 0; i < 1000; ++i) many += "property uchar q" + std::to_string(i) + "\n";
  const PlyHeader h = parsePlyHeader(header("ascii", "element vertex 0\n" + kXyzFloat + many), "h.ply");
  EXPECT_EQ(h.elements.at(0).properties.size(), 1003u);
}

TEST(PlyMalformed, TruncatedBinaryVertices) {
  Bin b;
  for (int i = 0; i < 4; ++i) b.put(1.f).put(2.f).put(3.f);
  b.put(1.f).put(2.f);
  // 10 declared rows of 12 bytes; 56 bytes present.
  expectIoError(header("binary_little_endian", "element vertex 10\n" + kXyzFloat) + b.s,
                "expected 120 bytes of vertex data, file has 56");
}
TEST(PlyMalformed, TruncatedBinaryFaces) {
  Bin b;
  for (int i = 0; i < 3; ++i) b.put(1.f).put(2.f).put(float(i));
  b.put<std::uint8_t>(3).put<std::int32_t>(0).put<std::int32_t>(1);  // second index missing bytes
  const std::string body = "element vertex 3\n" + kXyzFloat + "element face 1\nproperty list uchar int vertex_indices\n";
  expectIoError(header("binary_little_endian", body) + b.s, "needs 12 bytes, file has 8 left");
  // A scalar after the list runs out of bytes.
  Bin c;
  for (int i = 0; i < 3; ++i) c.put(1.f).put(2.f).put(float(i));
  c.put<std::uint8_t>(3).put<std::int32_t>(0).put<std::int32_t>(1).put<std::int32_t>(2).put<std::uint8_t>(1);
  const std::string body2 = "element vertex 3\n" + kXyzFloat +
                            "element face 1\nproperty list uchar int vertex_indices\nproperty int flags\n";
  expectIoError(header("binary_little_endian", body2) + c.s, "truncated data: face 0 property 'flags'");
}
TEST(PlyMalformed, TruncatedAscii) {
  expectIoError(header("ascii", "element vertex 3\n" + kXyzFloat) + "1.0 2.0 3.0\n1.0 2.0 3.0\n",
                "element 'vertex' declares 3 rows, the file ends at row 2");
}
TEST(PlyMalformed, TrailingBytes) {
  Bin b;
  b.put(1.f).put(2.f).put(3.f).put<std::uint8_t>(0);
  expectIoError(header("binary_little_endian", "element vertex 1\n" + kXyzFloat) + b.s, "1 trailing bytes after the last element");
  expectIoError(kOneVertexAscii + "4 5 6\n", "unexpected data after the last element");
}
TEST(PlyMalformed, CountsThatCannotFit) {
  // Checked against the bytes present before anything is allocated (a 1e12-point cloud would need 12 TB).
  expectIoError(header("binary_little_endian", "element vertex 1000000000000\n" + kXyzFloat) + "abcd",
                "expected 12000000000000 bytes of vertex data, file has 4");
  expectIoError(header("binary_little_endian", "element vertex 18446744073709551615\n" + kXyzFloat) + "abcd",
                "expected more than 18446744073709551615 bytes of vertex data");
  expectIoError(header("ascii", "element vertex 4000000000\n" + kXyzFloat) + "1 2 3\n", "the ascii data has only 6 bytes left");
  const std::string faces = "element vertex 1\n" + kXyzFloat + "element face 4000000000\nproperty list uchar int vertex_indices\n";
  Bin b;
  b.put(0.f).put(0.f).put(0.f).put<std::uint8_t>(3);
  expectIoError(header("binary_little_endian", faces) + b.s, "expected at least 4000000000 bytes of face data, file has 1");
  // Unknown elements too.
  expectIoError(header("binary_little_endian", "element vertex 0\n" + kXyzFloat + "element junk 4000000000\nproperty double v\n"),
                "expected 32000000000 bytes of junk data, file has 0");
}
TEST(PlyMalformed, AbsurdListCounts) {
  const std::string body = "element vertex 3\n" + kXyzFloat + "element face 1\nproperty list uint int vertex_indices\n";
  Bin b;
  for (int i = 0; i < 3; ++i) b.put(1.f).put(2.f).put(float(i));
  b.put<std::uint32_t>(4000000000u).put<std::int32_t>(0).put<std::int32_t>(1).put<std::int32_t>(2);
  expectIoError(header("binary_little_endian", body) + b.s, "count 4000000000 needs 16000000000 bytes, file has 12 left");
  const std::string signed_body = "element vertex 3\n" + kXyzFloat + "element face 1\nproperty list char int vertex_indices\n";
  Bin s;
  for (int i = 0; i < 3; ++i) s.put(1.f).put(2.f).put(float(i));
  s.put<std::int8_t>(-1);
  expectIoError(header("binary_little_endian", signed_body) + s.s, "has negative count -1");
  expectIoError(header("ascii", body) + "0 0 0\n0 0 1\n0 0 2\n4000000000 0 1 2\n", "cannot fit in the");
  // In an unknown element as well.
  Bin u;
  u.put(1.f).put(2.f).put(3.f).put<std::uint32_t>(1000000u);
  expectIoError(header("binary_little_endian", "element vertex 1\n" + kXyzFloat + "element extra 1\nproperty list uint float v\n") + u.s,
                "element 'extra' row 0: list 'v' count 1000000");
}
TEST(PlyMalformed, AsciiTokenNotANumber) {
  expectIoError(header("ascii", "element vertex 1\n" + kXyzFloat) + "1 two 3\n", "'two' is not a valid float");
  expectIoError(header("ascii", "element vertex 1\n" + kXyzFloat) + "1 2.5.1 3\n", "'2.5.1' is not a valid float");
  expectIoError(header("ascii", "element vertex 1\n" + kXyzFloat + "property int class_idx\n") + "1 2 3 4.5\n",
                "'4.5' is not a valid int");
  expectIoError(header("ascii", "element vertex 1\n" + kXyzFloat + "property uchar red\nproperty uchar green\nproperty uchar blue\n") +
                    "1 2 3 -- 0 0\n",
                "'--' is not a valid uchar");
}
TEST(PlyMalformed, AsciiValueOutOfRange) {
  const std::string rgb = "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  expectIoError(header("ascii", "element vertex 1\n" + kXyzFloat + rgb) + "1 2 3 300 0 0\n", "'300' is out of range for uchar");
  expectIoError(header("ascii", "element vertex 1\n" + kXyzFloat + rgb) + "1 2 3 -1 0 0\n", "'-1' is out of range for uchar");
  expectIoError(header("ascii", "element vertex 1\n" + kXyzFloat) + "1 1e39 3\n", "'1e39' is out of range for float");
  expectIoError(header("ascii", "element vertex 1\nproperty double x\nproperty double y\nproperty double z\n") + "1 1e999 3\n",
                "'1e999' is out of range for double");
  expectIoError(header("ascii", "element vertex 1\n" + kXyzFloat + "property int class_idx\n") + "1 2 3 99999999999999999999\n",
                "out of range for int");
  expectIoError(header("ascii", "element vertex 1\n" + kXyzFloat + "property uint class_idx\n") + "1 2 3 3000000000\n",
                "does not fit a 32-bit integer");
}
TEST(PlyMalformed, TooFewOrTooManyTokens) {
  expectIoError(header("ascii", "element vertex 2\n" + kXyzFloat) + "1.0 2.0 3.0\n4.0 5.0\n",
                "line 9: too few values on the line for vertex 1");
  expectIoError(header("ascii", "element vertex 2\n" + kXyzFloat) + "1 2 3 4\n5 6 7\n", "line 8: too many values for vertex 0");
  const std::string faces = "element vertex 3\n" + kXyzFloat + "element face 1\nproperty list uchar int vertex_indices\n";
  expectIoError(header("ascii", faces) + "0 0 0\n0 0 1\n0 0 2\n4 0 1 2\n", "too few values on the line for face 0");
}
TEST(PlyMalformed, NonFiniteCoordinate) {
  Bin b;
  b.put(1.f).put(2.f).put(3.f).put(1.f).put(2.f).put(3.f);
  b.put(1.f).put(std::numeric_limits<float>::quiet_NaN()).put(3.f);
  expectIoError(header("binary_little_endian", "element vertex 3\n" + kXyzFloat) + b.s, "vertex 2 has a non-finite coordinate");
  expectIoError(header("ascii", "element vertex 2\n" + kXyzFloat) + "1 2 3\ninf 2 3\n", "vertex 1 has a non-finite coordinate");
  expectIoError(header("ascii", "element vertex 1\n" + kXyzFloat) + "1 2 nan\n", "vertex 0 has a non-finite coordinate");
}
TEST(PlyMalformed, CoordinateOutOfFloatRange) {
  Bin b;
  b.put(1.0).put(1e300).put(3.0);
  expectIoError(header("binary_little_endian", "element vertex 1\nproperty double x\nproperty double y\nproperty double z\n") + b.s,
                "vertex 0: property 'y' value 1e+300 is out of float range");
}
TEST(PlyMalformed, NonFiniteNormal) {
  const std::string body = "element vertex 2\n" + kXyzFloat + "property float nx\nproperty float ny\nproperty float nz\n";
  Bin b;
  b.put(1.f).put(2.f).put(3.f).put(0.f).put(0.f).put(1.f);
  b.put(1.f).put(2.f).put(3.f).put(0.f).put(-std::numeric_limits<float>::infinity()).put(1.f);
  expectIoError(header("binary_little_endian", body) + b.s, "vertex 1 has a non-finite normal");
}
TEST(PlyMalformed, NonFiniteRadius) {
  expectIoError(header("ascii", "element vertex 1\n" + kXyzFloat + "property float radius\n") + "1 2 3 nan\n",
                "vertex 0 has a non-finite radius");
}
TEST(PlyMalformed, FaceIndexOutOfRange) {
  const std::string body = "element vertex 3\n" + kXyzFloat + "element face 2\nproperty list uchar int vertex_indices\n";
  const std::string verts = "0 0 0\n1 0 0\n0 1 0\n";
  expectIoError(header("ascii", body) + verts + "3 0 1 2\n3 0 -1 2\n", "face 1: negative vertex index -1");
  expectIoError(header("ascii", body) + verts + "3 0 1 3\n3 0 1 2\n", "face 0: vertex index 3 out of range (the file has 3 vertices)");
  Bin b;
  for (int i = 0; i < 3; ++i) b.put(1.f).put(2.f).put(float(i));
  b.put<std::uint8_t>(3).put<std::int32_t>(0).put<std::int32_t>(1).put<std::int32_t>(2);
  b.put<std::uint8_t>(3).put<std::int32_t>(0).put<std::int32_t>(1).put<std::int32_t>(-2147483647 - 1);
  expectIoError(header("binary_little_endian", body) + b.s, "face 1: negative vertex index -2147483648");
  const std::string fbody = "element vertex 3\n" + kXyzFloat + "element face 1\nproperty list uchar float vertex_indices\n";
  expectIoError(header("ascii", fbody) + verts + "3 0 1.5 2\n", "face 0: vertex index 1.5 is not an integer");
}
TEST(PlyMalformed, FaceWithFewerThanThreeVertices) {
  const std::string body = "element vertex 3\n" + kXyzFloat + "element face 2\nproperty list uchar int vertex_indices\n";
  expectIoError(header("ascii", body) + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n2 0 1\n", "face 1 has 2 vertices, at least 3 needed");
  expectIoError(header("ascii", body) + "0 0 0\n1 0 0\n0 1 0\n0\n3 0 1 2\n", "face 0 has 0 vertices");
}
TEST(PlyMalformed, FaceWithoutIndexList) {
  expectIoError(header("ascii", "element vertex 1\n" + kXyzFloat + "element face 1\nproperty int vertex_indices\n") + "0 0 0\n1\n",
                "face property 'vertex_indices' is not a list");
  expectIoError(header("ascii", "element vertex 1\n" + kXyzFloat + "element face 1\nproperty list uchar int corners\n") +
                    "0 0 0\n1 0\n",
                "face element has no vertex_indices");
}
TEST(PlyMalformed, LabelsOutsideInt32) {
  Bin b;
  b.put(1.f).put(2.f).put(3.f).put<std::uint32_t>(3000000000u);
  expectIoError(header("binary_little_endian", "element vertex 1\n" + kXyzFloat + "property uint instance_idx\n") + b.s,
                "vertex 0: property 'instance_idx' value 3000000000 does not fit a 32-bit integer");
  Bin d;
  d.put(1.f).put(2.f).put(3.f).put(1e10);
  expectIoError(header("binary_little_endian", "element vertex 1\n" + kXyzFloat + "property double class_idx\n") + d.s,
                "property 'class_idx' value 10000000000 does not fit a 32-bit integer");
  Bin n;
  n.put(1.f).put(2.f).put(3.f).put(std::numeric_limits<float>::quiet_NaN());
  expectIoError(header("binary_little_endian", "element vertex 1\n" + kXyzFloat + "property float label\n") + n.s,
                "does not fit a 32-bit integer");
}
TEST(PlyMalformed, ColourOutOfRange) {
  const std::string rgb = "property ushort red\nproperty ushort green\nproperty ushort blue\n";
  Bin b;
  b.put(1.f).put(2.f).put(3.f).put<std::uint16_t>(1).put<std::uint16_t>(300).put<std::uint16_t>(1);
  expectIoError(header("binary_little_endian", "element vertex 1\n" + kXyzFloat + rgb) + b.s,
                "property 'green' value 300 is not a colour value in 0..255");
}
TEST(PlyMalformed, FileOverSizeLimit) {
  PlyReadParams p;
  p.max_bytes = 16;
  expectIoError(kOneVertexAscii, "exceeds the limit of 16", p);
  EXPECT_THROW(parsePly(kOneVertexAscii, "limit.ply", p), IoError);
}
TEST(PlyMalformed, MissingFile) {
  EXPECT_THROW(readPly((fixtures::freshDir() / "absent.ply").string()), IoError);
}

// ---- fuzzer regressions -----------------------------------------------------------------------------------
// Every file in tests/io/regressions/ once crashed or hung an earlier version of the reader (see its name
// and tests/io/regressions/README.md). Now each must either parse or throw IoError naming the path.
TEST(PlyRegressions, FuzzerFindingsFailCleanly) {
  const std::filesystem::path dir = RESCAN_IO_REGRESSIONS_DIR;
  std::size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".ply") continue;
    ++files;
    const std::string path = entry.path().string();
    try {
      (void)readPly(path);
    } catch (const IoError& e) {
      EXPECT_EQ(std::string(e.what()).rfind(path + ": ", 0), 0u) << e.what();
    }
  }
  EXPECT_GT(files, 0u);
}

// The fuzzer's seed corpus (fuzz/make_corpus.py) is valid input of every flavour.
TEST(PlyRegressions, SeedCorpusParses) {
  std::size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(RESCAN_FUZZ_CORPUS_DIR)) {
    ++files;
    SCOPED_TRACE(entry.path().string());
    const PlyData d = readPly(entry.path().string());
    EXPECT_FALSE(d.mesh.vertices.empty());
    EXPECT_NO_THROW(d.mesh.validate());
  }
  EXPECT_GE(files, 5u);
}

}  // namespace
}  // namespace rescan::io
