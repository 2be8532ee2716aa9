#pragma once
// Private to engine/io's PLY reader: the face element. The vertex index list is `vertex_indices` (or
// `vertex_index`); every polygon is triangulated as a fan, its indices must be integers in
// [0, vertex count) and it needs at least 3 of them (IoError otherwise). Other face properties are skipped.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "engine/io/ply.h"
#include "engine/io/ply_layout.h"
#include "engine/io/ply_sources.h"

namespace rescan::io::detail {

// The index of the face element's vertex index list among its properties (0 without a face element).
std::size_t faceIndexProperty(const PlyHeader& h, const std::string& path);

void readFaces(BinarySource& src, const Elem& e, std::size_t index_prop, std::uint64_t vertex_count,
               std::vector<std::array<std::uint32_t, 3>>& faces, const std::string& path);
void readFaces(AsciiSource& src, const Elem& e, std::size_t index_prop, std::uint64_t vertex_count,
               std::vector<std::array<std::uint32_t, 3>>& faces, const std::string& path);

}  // namespace rescan::io::detail
