#pragma once
// Internal to engine/points (not part of the module's public API): the uniform cell layout shared by
// GridIndex and Poisson-disk sampling.
//
// Cells are cubes of side `cell` anchored at the bounding-box minimum of the indexed points, so every cell
// coordinate is in [0, dims). A cell's key packs its coordinates as bit fields, x lowest, then y, then z
// (each field as wide as its axis needs): the cells of one x-row are consecutive keys, so a sorted key
// array holds each row as one contiguous run, and decoding is shifts and masks.
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "engine/core/math.h"

namespace rescan::points::detail {

// At most 2^21 cells per axis, so a key always fits in 63 bits (and never equals CellHash's empty marker).
inline constexpr std::int64_t kMaxCellsPerAxis = std::int64_t{1} << 21;

struct CellLayout {
  Vec3d origin = Vec3d::Zero();       // bounding-box minimum of the indexed points, metres
  double cell = 1.0;                   // metres
  double inv_cell = 1.0;
  std::array<std::int64_t, 3> dims{1, 1, 1};
  int shift_y = 1, shift_z = 2;        // bit offsets of the y and z fields
  int key_bits = 3;                    // bits used by a key

  // Cell coordinate of a point on `axis`, clamped to [0, dims).
  std::int64_t coord(float v, int axis) const {
    double c = (static_cast<double>(v) - origin[axis]) * inv_cell;
    c = c < 0.0 ? 0.0 : c;
    const auto i = static_cast<std::int64_t>(c < static_cast<double>(dims[axis]) ? c : static_cast<double>(dims[axis] - 1));
    return i < dims[axis] ? i : dims[axis] - 1;
  }
  std::uint64_t key(std::int64_t x, std::int64_t y, std::int64_t z) const {
    return static_cast<std::uint64_t>(x) | (static_cast<std::uint64_t>(y) << shift_y) |
           (static_cast<std::uint64_t>(z) << shift_z);
  }
  std::uint64_t keyOf(const Vec3f& p) const { return key(coord(p.x(), 0), coord(p.y(), 1), coord(p.z(), 2)); }
  std::array<std::int64_t, 3> decode(std::uint64_t k) const {
    const std::uint64_t mx = (std::uint64_t{1} << shift_y) - 1, my = (std::uint64_t{1} << (shift_z - shift_y)) - 1;
    return {static_cast<std::int64_t>(k & mx), static_cast<std::int64_t>((k >> shift_y) & my),
            static_cast<std::int64_t>(k >> shift_z)};
  }
};

// Layout for `points` at `cell` metres. Throws InvalidArgument (message starting with `what`) for a
// non-positive or non-finite cell, a non-finite coordinate, or an extent that needs more than
// kMaxCellsPerAxis cells on an axis. `points` must not be empty.
CellLayout makeLayout(std::span<const Vec3f> points, double cell, const char* what);

// Points grouped by cell: the cells in ascending key order, each cell's points in ascending index order.
struct SortedCells {
  std::vector<std::uint64_t> keys;    // one per non-empty cell, ascending
  std::vector<std::uint32_t> begin;   // cell c holds order[begin[c] .. begin[c+1]); size keys.size() + 1
  std::vector<std::uint32_t> order;   // point indices
};
SortedCells sortByCell(std::span<const Vec3f> points, const CellLayout& layout);

// Open-addressing hash from cell key to cell number. Built once, then read-only (thread-safe lookups).
class CellHash {
 public:
  static constexpr std::uint64_t kEmpty = ~std::uint64_t{0};
  void build(std::span<const std::uint64_t> keys);
  // Cell number of `key`, or -1 when the cell is empty.
  std::int64_t find(std::uint64_t key) const {
    if (slot_keys_.empty()) return -1;
    for (std::uint64_t s = slotOf(key);; s = (s + 1) & mask_) {
      const std::uint64_t k = slot_keys_[s];
      if (k == key) return slot_cells_[s];
      if (k == kEmpty) return -1;
    }
  }

 private:
  std::uint64_t slotOf(std::uint64_t key) const {
    key = (key ^ (key >> 31)) * 0x7FB5D329728EA185ull;
    key = (key ^ (key >> 27)) * 0x81DADEF4BC2DD44Dull;
    return (key ^ (key >> 33)) & mask_;
  }
  std::vector<std::uint64_t> slot_keys_;
  std::vector<std::uint32_t> slot_cells_;
  std::uint64_t mask_ = 0;
};

}  // namespace rescan::points::detail
