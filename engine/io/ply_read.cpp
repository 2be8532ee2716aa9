// PLY reader (parsePly, readPly, readPointCloud; formats in README "Formats / PLY"): the header
// (ply_header.cpp), the vertex element mapped onto a PointCloud (ply_vertex.*), faces triangulated
// (ply_faces.*), every other element skipped, over a bounds-checked binary or ascii source (ply_sources.h).
//
// Hardening: the whole file is in memory and every read is bounds-checked. Before anything is allocated
// for an element, its declared row count times the smallest possible row size is compared with the bytes
// left, so no allocation is larger than the file can justify. Every failure is an IoError whose message
// starts with the path and fits on one line.
#include <cmath>
#include <cstdint>
#include <string>
#include <utility>

#include "engine/core/error.h"
#include "engine/core/fs.h"
#include "engine/io/ply.h"
#include "engine/io/ply_faces.h"
#include "engine/io/ply_layout.h"
#include "engine/io/ply_sources.h"
#include "engine/io/ply_text.h"
#include "engine/io/ply_types.h"
#include "engine/io/ply_vertex.h"

namespace rescan::io {
namespace {

using detail::fail;
using detail::num;

// The elements of an ascii body in header order, then nothing but blank space to the end of the file.
void readAsciiBody(std::string_view bytes, const PlyHeader& h, const detail::VertexPlan& plan, std::uint64_t vertex_count,
                   std::size_t index_prop, PlyData& out, const std::string& path) {
  std::uint64_t header_lines = 0;
  for (std::uint64_t i = 0; i < h.data_offset; ++i) header_lines += bytes[i] == '\n';
  detail::AsciiSource src(bytes, h.data_offset, header_lines + 1, path);
  for (const PlyElement& pe : h.elements) {
    const detail::Elem e = detail::compile(pe);
    if (e.props.empty()) continue;  // rows without values take no text
    detail::checkRowCount(e, true, src.remaining(), path);
    if (e.name == "vertex") {
      const detail::VertexSink sink(out.mesh.vertices, plan, static_cast<std::size_t>(e.count));
      detail::readVerticesGeneric(src, e, plan, sink, path);
    } else if (e.name == "face") {
      detail::readFaces(src, e, index_prop, vertex_count, out.mesh.faces, path);
    } else {
      detail::skipElementGeneric(src, e);
    }
  }
  std::uint64_t p = src.pos();
  std::uint64_t line = src.line();
  while (p < bytes.size() && (detail::isSep(bytes[p]) || bytes[p] == '\n')) line += bytes[p++] == '\n';
  if (p < bytes.size()) fail(path, "line " + num(line) + ": unexpected data after the last element");
}

// The elements of a binary body in header order, which must end exactly at the end of the file.
void readBinaryBody(std::string_view bytes, const PlyHeader& h, const detail::VertexPlan& plan, std::uint64_t vertex_count,
                    std::size_t index_prop, PlyData& out, const std::string& path) {
  const bool swap = (h.format == PlyFormat::kBinaryBigEndian) == detail::hostIsLittleEndian();
  detail::BinarySource src(bytes, h.data_offset, swap, path);
  for (const PlyElement& pe : h.elements) {
    const detail::Elem e = detail::compile(pe);
    detail::checkRowCount(e, false, src.remaining(), path);
    if (e.name == "vertex") {
      const detail::VertexSink sink(out.mesh.vertices, plan, static_cast<std::size_t>(e.count));
      if (e.fixed)
        detail::readVerticesFixed(src, e, plan, sink, path);
      else
        detail::readVerticesGeneric(src, e, plan, sink, path);
    } else if (e.name == "face") {
      detail::readFaces(src, e, index_prop, vertex_count, out.mesh.faces, path);
    } else if (e.fixed) {
      src.advance(e.count * e.row_size);  // checked by checkRowCount
    } else {
      detail::skipElementGeneric(src, e);
    }
  }
  if (src.remaining() != 0)
    fail(path, num(src.remaining()) + " trailing bytes after the last element (" + formatName(h.format) + ")");
}

}  // namespace

PlyData parsePly(std::string_view bytes, const std::string& path, const PlyReadParams& params) {
  if (!(std::isfinite(params.frame.scale) && params.frame.scale > 0.0))
    throw InvalidArgument(path + ": the scale (metres per file unit) must be finite and positive, got " +
                          num(params.frame.scale));
  if (bytes.size() > params.max_bytes)
    fail(path, "file of " + num(static_cast<std::uint64_t>(bytes.size())) + " bytes exceeds the limit of " +
                   num(params.max_bytes));
  PlyData out;
  out.header = parsePlyHeader(bytes, path);
  const PlyHeader& h = out.header;
  const PlyElement* vertex_el = h.find("vertex");
  if (!vertex_el) fail(path, "no vertex element");
  const detail::Elem vertex = detail::compile(*vertex_el);
  const detail::VertexPlan plan = detail::planVertex(vertex, path, params);
  const std::size_t index_prop = detail::faceIndexProperty(h, path);
  if (h.format == PlyFormat::kAscii)
    readAsciiBody(bytes, h, plan, vertex.count, index_prop, out, path);
  else
    readBinaryBody(bytes, h, plan, vertex.count, index_prop, out, path);
  detail::finishVertices(out.mesh.vertices, plan, params, path);
  if (plan.has(detail::kClass)) out.label_names.class_property = std::string(vertex.props[static_cast<std::size_t>(plan.prop[detail::kClass])].name);
  if (plan.has(detail::kInstance))
    out.label_names.instance_property = std::string(vertex.props[static_cast<std::size_t>(plan.prop[detail::kInstance])].name);
  return out;
}

PlyData readPly(const std::string& path, const PlyReadParams& params) {
  const fs::MappedFile file(path, params.max_bytes);
  return parsePly(file.view(), path, params);
}

PointCloud readPointCloud(const std::string& path, const PlyReadParams& params) {
  PlyData d = readPly(path, params);
  if (d.has_faces())
    fail(path, "has " + num(static_cast<std::uint64_t>(d.mesh.faces.size())) +
                   " triangles, it is a mesh, not a point cloud (use readPly and points::sampleMesh)");
  return std::move(d.mesh.vertices);
}

PointCloud readVertices(const std::string& path, const PlyReadParams& params) {
  return std::move(readPly(path, params).mesh.vertices);
}

PlyLabelNames labelNamesOrDefault(const PlyLabelNames& found) {
  PlyLabelNames names;
  if (!found.class_property.empty()) names.class_property = found.class_property;
  if (!found.instance_property.empty()) names.instance_property = found.instance_property;
  return names;
}

}  // namespace rescan::io
