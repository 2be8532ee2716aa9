// The face element of the PLY reader (ply_faces.h).
#include "engine/io/ply_faces.h"

#include <algorithm>
#include <cmath>
#include <type_traits>

#include "engine/io/ply_text.h"
#include "engine/io/ply_types.h"

namespace rescan::io::detail {
namespace {

template <class Src>
void readFaceRows(Src& src, const Elem& e, std::size_t index_prop, std::uint64_t vertex_count,
                  std::vector<std::array<std::uint32_t, 3>>& faces, const std::string& path) {
  // A valid face takes at least its count and three indices (binary) or four values (ascii): reserve no
  // more triangles than the bytes left can hold, whatever the declared count.
  const std::uint64_t min_face = std::is_same_v<Src, AsciiSource>
                                     ? 8
                                     : e.min_row + 3 * typeSize(e.props[index_prop].type);
  faces.reserve(static_cast<std::size_t>(std::min(e.count, src.remaining() / min_face)));
  std::vector<std::uint32_t> poly;
  forEachRowProperty(src, e, [&](std::uint64_t row, std::size_t i, const Prop& p, Ctx& c) {
    if (i != index_prop) {
      skipProperty(src, p, c);
      return;
    }
    const std::uint64_t n = src.listCount(p, c);
    if (n < 3) fail(path, "face " + num(row) + " has " + num(n) + " vertices, at least 3 needed");
    poly.clear();
    for (std::uint64_t k = 0; k < n; ++k) {
      const double v = src.scalar(p.type, c);
      if (!(v == std::floor(v))) fail(path, "face " + num(row) + ": vertex index " + num(v) + " is not an integer");
      if (v < 0) fail(path, "face " + num(row) + ": negative vertex index " + num(v));
      if (v >= static_cast<double>(vertex_count) || v > 4294967295.0)
        fail(path, "face " + num(row) + ": vertex index " + num(v) + " out of range (the file has " +
                       num(vertex_count) + " vertices)");
      poly.push_back(static_cast<std::uint32_t>(v));
    }
    for (std::size_t k = 1; k + 1 < poly.size(); ++k) faces.push_back({poly[0], poly[k], poly[k + 1]});
  });
}

}  // namespace

std::size_t faceIndexProperty(const PlyHeader& h, const std::string& path) {
  std::size_t index_prop = 0;
  if (const PlyElement* face_el = h.find("face")) {
    bool found = false;
    for (const char* n : {"vertex_indices", "vertex_index"}) {
      for (std::size_t i = 0; i < face_el->properties.size() && !found; ++i)
        if (face_el->properties[i].name == n) {
          if (!face_el->properties[i].is_list) fail(path, std::string("face property '") + n + "' is not a list");
          index_prop = i;
          found = true;
        }
      if (found) break;
    }
    if (!found) fail(path, "face element has no vertex_indices (or vertex_index) list");
  }
  return index_prop;
}

void readFaces(BinarySource& src, const Elem& e, std::size_t index_prop, std::uint64_t vertex_count,
               std::vector<std::array<std::uint32_t, 3>>& faces, const std::string& path) {
  readFaceRows(src, e, index_prop, vertex_count, faces, path);
}

void readFaces(AsciiSource& src, const Elem& e, std::size_t index_prop, std::uint64_t vertex_count,
               std::vector<std::array<std::uint32_t, 3>>& faces, const std::string& path) {
  readFaceRows(src, e, index_prop, vertex_count, faces, path);
}

}  // namespace rescan::io::detail
