// PLY writer: the exact inverse of the reader (ply_read.cpp). Binary rows are written field by field in the
// reference order (README "Formats / PLY"); ascii floats use the shortest representation that reads back
// to the same float (std::to_chars), so every format round-trips bit-exactly.
#include <array>
#include <charconv>
#include <cmath>
#include <string>

#include "engine/core/error.h"
#include "engine/core/fs.h"
#include "engine/core/math.h"
#include "engine/io/ply.h"
#include "engine/io/ply_types.h"

namespace rescan::io {
namespace {

constexpr Rgb kGrey{128, 128, 128};  // colour of points without one, in the reference layout

struct Layout {
  bool normals, colors, radius, classes, instances;
};

Layout layoutFor(const PointCloud& c, const PlyWriteParams& p) {
  if (p.reference_layout) return {true, true, true, true, true};
  return {c.hasNormals(), c.hasColors(), c.hasRadius(), c.hasClasses(), c.hasInstances()};
}

// The label properties written and the instance convention of their name (the reader's, ply_vertex.cpp):
// instance_idx writes no instance as 1024, objectId and instance as 0.
struct Labels {
  std::string class_name, instance_name;
  std::int32_t none = kPlyNoInstance;
};

Labels labelsFor(const PlyLabelNames& n) {
  const std::string& c = n.class_property;
  const std::string& i = n.instance_property;
  if (c != "class_idx" && c != "label" && c != "NYU40")
    throw InvalidArgument("serializePly: class property name '" + c + "' is not one the reader knows (class_idx, label, NYU40)");
  if (i != "instance_idx" && i != "objectId" && i != "instance")
    throw InvalidArgument("serializePly: instance property name '" + i +
                          "' is not one the reader knows (instance_idx, objectId, instance)");
  return {c, i, i == "instance_idx" ? kPlyNoInstance : 0};
}

void checkCloud(const PointCloud& c, const Labels& labels) {
  c.validate("serializePly");
  if (const auto i = firstNonFinite(c); i >= 0)
    throw InvalidArgument("serializePly: vertex " + std::to_string(i) + " has a non-finite coordinate");
  for (std::size_t i = 0; i < c.normals.size(); ++i)
    if (!c.normals[i].allFinite())
      throw InvalidArgument("serializePly: vertex " + std::to_string(i) + " has a non-finite normal");
  for (std::size_t i = 0; i < c.radius.size(); ++i)
    if (!std::isfinite(c.radius[i]))
      throw InvalidArgument("serializePly: vertex " + std::to_string(i) + " has a non-finite radius");
  // The convention's no-instance value (instance_idx 1024, objectId 0) and negative values read back as
  // kNoInstance, so they cannot be written.
  for (std::size_t i = 0; i < c.instance_id.size(); ++i) {
    const std::int32_t id = c.instance_id[i];
    if (id != kNoInstance && (id < 0 || id == labels.none))
      throw InvalidArgument("serializePly: vertex " + std::to_string(i) + " has instance id " + std::to_string(id) +
                            ", which cannot be written as " + labels.instance_name + " (" + std::to_string(labels.none) +
                            " and negative values mean no instance)");
  }
}

std::string header(const PointCloud& c, const Layout& l, const Labels& labels, std::size_t faces, bool mesh, PlyFormat f) {
  std::string h = "ply\nformat ";
  h += formatName(f);
  h += " 1.0\ncomment rescan engine\nelement vertex " + std::to_string(c.size()) + "\n";
  h += "property float x\nproperty float y\nproperty float z\n";
  if (l.normals) h += "property float nx\nproperty float ny\nproperty float nz\n";
  if (l.colors) h += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  if (l.radius) h += "property float radius\n";
  if (l.classes) h += "property int " + labels.class_name + "\n";
  if (l.instances) h += "property int " + labels.instance_name + "\n";
  if (mesh) h += "element face " + std::to_string(faces) + "\nproperty list uchar int vertex_indices\n";
  h += "end_header\n";
  return h;
}

// The values of one point as written (frame already converted, absent attributes defaulted).
struct Row {
  Vec3f p, n;
  Rgb rgb;
  float radius;
  std::int32_t cls, inst;
};

// From the engine's frame to the file's (ScanFrame): divided by the scale, then rotated back to Z-up.
struct ToFile {
  const Pose* rotation = nullptr;  // Y-up -> Z-up, when the file is Z-up
  float scale = 1.f;               // metres per file unit
  std::int32_t no_instance = kPlyNoInstance;  // the instance convention's "none" (Labels::none)
};

Row rowOf(const PointCloud& c, std::size_t i, const ToFile& to_file) {
  Row r;
  r.p = c.positions[i];
  r.n = c.hasNormals() ? c.normals[i] : Vec3f::Zero();
  r.radius = c.hasRadius() ? c.radius[i] : 0.f;
  if (to_file.scale != 1.f) {
    r.p /= to_file.scale;
    r.radius /= to_file.scale;
  }
  if (to_file.rotation) {
    r.p = to_file.rotation->apply(r.p);
    r.n = to_file.rotation->rotate(r.n);
  }
  r.rgb = c.hasColors() ? c.colors[i] : kGrey;
  r.cls = c.hasClasses() ? c.class_id[i] : 0;
  r.inst = !c.hasInstances() || c.instance_id[i] == kNoInstance ? to_file.no_instance : c.instance_id[i];
  return r;
}

template <bool Swap>
void writeBinary(std::string& out, const PointCloud& c, const Layout& l, const ToFile& to_file,
                 const std::vector<std::array<std::uint32_t, 3>>* faces) {
  const std::size_t row = 12 + (l.normals ? 12 : 0) + (l.colors ? 3 : 0) + (l.radius ? 4 : 0) + (l.classes ? 4 : 0) +
                          (l.instances ? 4 : 0);
  std::size_t at = out.size();
  out.resize(at + row * c.size() + (faces ? 13 * faces->size() : 0));
  char* o = out.data() + at;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Row r = rowOf(c, i, to_file);
    for (int k = 0; k < 3; ++k, o += 4) detail::store<float, Swap>(o, r.p[k]);
    if (l.normals)
      for (int k = 0; k < 3; ++k, o += 4) detail::store<float, Swap>(o, r.n[k]);
    if (l.colors)
      for (int k = 0; k < 3; ++k) *o++ = static_cast<char>(r.rgb[static_cast<std::size_t>(k)]);
    if (l.radius) detail::store<float, Swap>(o, r.radius), o += 4;
    if (l.classes) detail::store<std::int32_t, Swap>(o, r.cls), o += 4;
    if (l.instances) detail::store<std::int32_t, Swap>(o, r.inst), o += 4;
  }
  if (faces)
    for (const auto& f : *faces) {
      *o++ = 3;
      for (auto v : f) detail::store<std::int32_t, Swap>(o, static_cast<std::int32_t>(v)), o += 4;
    }
}

template <typename T>
void append(std::string& s, T v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  s.append(buf, r.ptr);
}

void writeAscii(std::string& out, const PointCloud& c, const Layout& l, const ToFile& to_file,
                const std::vector<std::array<std::uint32_t, 3>>* faces) {
  out.reserve(out.size() + c.size() * 96 + (faces ? faces->size() * 24 : 0));
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Row r = rowOf(c, i, to_file);
    auto f = [&](float v) {
      append(out, v);
      out += ' ';
    };
    for (int k = 0; k < 3; ++k) f(r.p[k]);
    if (l.normals)
      for (int k = 0; k < 3; ++k) f(r.n[k]);
    if (l.colors)
      for (auto v : r.rgb) append(out, static_cast<int>(v)), out += ' ';
    if (l.radius) f(r.radius);
    if (l.classes) append(out, r.cls), out += ' ';
    if (l.instances) append(out, r.inst), out += ' ';
    out.back() = '\n';
  }
  if (faces)
    for (const auto& fc : *faces) {
      out += '3';
      for (auto v : fc) out += ' ', append(out, v);
      out += '\n';
    }
}

std::string serialize(const PointCloud& c, const std::vector<std::array<std::uint32_t, 3>>* faces,
                      const PlyWriteParams& params) {
  const Labels labels = labelsFor(params.label_names);
  checkCloud(c, labels);
  if (faces)
    for (const auto& f : *faces)
      for (auto v : f)
        if (v > 2147483647u) throw InvalidArgument("serializePly: vertex index " + std::to_string(v) + " exceeds int");
  const Layout l = layoutFor(c, params);
  if (!(std::isfinite(params.frame.scale) && params.frame.scale > 0.0))
    throw InvalidArgument("serializePly: the scale (metres per file unit) must be finite and positive, got " +
                          std::to_string(params.frame.scale));
  const Pose to_z_up = zUpToYUp().inverse();
  const ToFile tf{params.frame.z_up ? &to_z_up : nullptr, static_cast<float>(params.frame.scale), labels.none};
  std::string out = header(c, l, labels, faces ? faces->size() : 0, faces != nullptr, params.format);
  switch (params.format) {
    case PlyFormat::kAscii: writeAscii(out, c, l, tf, faces); break;
    case PlyFormat::kBinaryLittleEndian:
      if (detail::hostIsLittleEndian()) writeBinary<false>(out, c, l, tf, faces);
      else writeBinary<true>(out, c, l, tf, faces);
      break;
    case PlyFormat::kBinaryBigEndian:
      if (detail::hostIsLittleEndian()) writeBinary<true>(out, c, l, tf, faces);
      else writeBinary<false>(out, c, l, tf, faces);
      break;
  }
  return out;
}

template <typename Geometry>
void writeTo(const std::string& path, const Geometry& g, const PlyWriteParams& params) {
  std::string bytes;
  try {
    bytes = serializePly(g, params);
  } catch (const InvalidArgument& e) {
    throw InvalidArgument(path + ": " + e.what());
  }
  fs::writeFileAtomic(path, bytes);
}

}  // namespace

std::string serializePly(const TriangleMesh& mesh, const PlyWriteParams& params) {
  mesh.validate("serializePly");
  return serialize(mesh.vertices, &mesh.faces, params);
}

std::string serializePly(const PointCloud& cloud, const PlyWriteParams& params) {
  return serialize(cloud, nullptr, params);
}

void writePly(const std::string& path, const PointCloud& cloud, const PlyWriteParams& params) {
  writeTo(path, cloud, params);
}

void writePly(const std::string& path, const TriangleMesh& mesh, const PlyWriteParams& params) {
  writeTo(path, mesh, params);
}

}  // namespace rescan::io
