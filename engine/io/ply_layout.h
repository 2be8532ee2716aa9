#pragma once
// Private to engine/io's PLY reader: an element of the header compiled for reading (PLY types resolved,
// binary row sizes), where an error happened for messages, and the row-count check that runs before
// anything is allocated for an element.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "engine/io/ply.h"
#include "engine/io/ply_types.h"

namespace rescan::io::detail {

// A property with its PLY types resolved.
struct Prop {
  std::string_view name;
  PlyType type = PlyType::kUint8;  // scalar type, or item type of a list
  bool is_list = false;
  PlyType count_type = PlyType::kUint8;
};

// An element ready for reading: its properties and binary row sizes.
struct Elem {
  std::string_view name;
  std::uint64_t count = 0;
  std::vector<Prop> props;
  bool fixed = true;            // no list properties: every row has row_size bytes
  std::uint64_t row_size = 0;   // binary bytes per row when fixed
  std::uint64_t min_row = 0;    // smallest possible binary row (lists empty)
};

// The header's element with its PLY types resolved (the header parser has validated them).
Elem compile(const PlyElement& e);

// Where an error happened, for messages.
struct Ctx {
  std::string_view element;
  std::uint64_t row = 0;
  std::uint64_t rows = 0;
  std::string_view prop;
};

// "vertex 3", "face 7", or "element 'x' row 2".
std::string rowName(const Ctx& c);

// Refuses a row count that cannot fit in the bytes left, before anything is allocated for it (ascii: at
// least two characters a value; binary: the fixed row size, or the smallest row with empty lists).
void checkRowCount(const Elem& e, bool ascii, std::uint64_t remaining, const std::string& path);

}  // namespace rescan::io::detail
