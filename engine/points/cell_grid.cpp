#include "engine/points/cell_grid.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <tbb/parallel_sort.h>

#include <atomic>
#include <bit>
#include <cmath>
#include <string>
#include <utility>

#include "engine/core/error.h"

namespace rescan::points::detail {
namespace {

// Stable LSD radix sort of `v` by bits [32, top_bit) (the cell key above the point index). The input is
// in index order and every pass is stable, so the result is ordered by (key, index).
void radixSortByHighBits(std::vector<std::uint64_t>& v, int top_bit) {
  constexpr int kBits = 11;
  constexpr std::size_t kBuckets = std::size_t{1} << kBits;
  std::vector<std::uint64_t> tmp(v.size());
  for (int shift = 32; shift < top_bit; shift += kBits) {
    std::vector<std::size_t> count(kBuckets + 1, 0);
    for (const std::uint64_t x : v) ++count[((x >> shift) & (kBuckets - 1)) + 1];
    for (std::size_t b = 1; b <= kBuckets; ++b) count[b] += count[b - 1];
    for (const std::uint64_t x : v) tmp[count[(x >> shift) & (kBuckets - 1)]++] = x;
    v.swap(tmp);
  }
}

}  // namespace

CellLayout makeLayout(std::span<const Vec3f> points, double cell, const char* what) {
  if (!(cell > 0.0) || !std::isfinite(cell))
    throw InvalidArgument(std::string(what) + ": cell size must be positive and finite, got " + std::to_string(cell));
  struct Acc {
    Aabb box;
    bool finite = true;
  };
  const Acc acc = tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, points.size(), 1 << 14), Acc{},
      [&](const tbb::blocked_range<std::size_t>& r, Acc a) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) {
          a.finite = a.finite && points[i].allFinite();
          a.box.extend(points[i]);
        }
        return a;
      },
      [](Acc a, const Acc& b) {
        a.box.extend(b.box);
        a.finite = a.finite && b.finite;
        return a;
      });
  if (!acc.finite) {
    std::size_t i = 0;
    while (points[i].allFinite()) ++i;  // name the first bad point, whatever the thread count
    throw InvalidArgument(std::string(what) + ": point " + std::to_string(i) + " has a non-finite coordinate");
  }
  const Aabb& box = acc.box;
  CellLayout l;
  l.origin = box.min.cast<double>();
  l.cell = cell;
  l.inv_cell = 1.0 / cell;
  for (int a = 0; a < 3; ++a) {
    const double extent = static_cast<double>(box.max[a]) - static_cast<double>(box.min[a]);
    const double cells = std::floor(extent * l.inv_cell) + 1.0;
    if (!(cells <= static_cast<double>(kMaxCellsPerAxis)))
      throw InvalidArgument(std::string(what) + ": extent " + std::to_string(extent) + " m on axis " + std::to_string(a) +
                            " needs more than 2^21 cells of " + std::to_string(cell) + " m");
    l.dims[a] = static_cast<std::int64_t>(cells);
  }
  // Field widths: at least one bit each (bit_width(0) is 0), at most 21.
  auto width = [](std::int64_t d) { return std::max(1, static_cast<int>(std::bit_width(static_cast<std::uint64_t>(d - 1)))); };
  l.shift_y = width(l.dims[0]);
  l.shift_z = l.shift_y + width(l.dims[1]);
  l.key_bits = l.shift_z + width(l.dims[2]);
  return l;
}

SortedCells sortByCell(std::span<const Vec3f> points, const CellLayout& layout) {
  const std::size_t n = points.size();
  SortedCells out;
  out.order.resize(n);
  // Sorting (key, index) pairs: the pair order is total, so any sort (and any thread count) gives the
  // same result. When every key fits in 32 bits the pair packs into one integer, which sorts faster.
  const bool packed = layout.key_bits <= 32;
  auto addCell = [&](std::uint64_t key, std::size_t i) {
    if (i == 0 || key != out.keys.back()) {
      out.keys.push_back(key);
      out.begin.push_back(static_cast<std::uint32_t>(i));
    }
  };
  if (packed) {
    std::vector<std::uint64_t> kv(n);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1 << 14), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t i = r.begin(); i != r.end(); ++i) kv[i] = (layout.keyOf(points[i]) << 32) | i;
    });
    radixSortByHighBits(kv, 32 + layout.key_bits);
    for (std::size_t i = 0; i < n; ++i) {
      out.order[i] = static_cast<std::uint32_t>(kv[i] & 0xFFFFFFFFu);
      addCell(kv[i] >> 32, i);
    }
  } else {
    std::vector<std::pair<std::uint64_t, std::uint32_t>> kv(n);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1 << 14), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t i = r.begin(); i != r.end(); ++i) kv[i] = {layout.keyOf(points[i]), static_cast<std::uint32_t>(i)};
    });
    tbb::parallel_sort(kv.begin(), kv.end());
    for (std::size_t i = 0; i < n; ++i) {
      out.order[i] = kv[i].second;
      addCell(kv[i].first, i);
    }
  }
  out.begin.push_back(static_cast<std::uint32_t>(n));
  return out;
}

void CellHash::build(std::span<const std::uint64_t> keys) {
  const std::uint64_t capacity = std::bit_ceil(std::max<std::uint64_t>(16, 2 * keys.size()));
  mask_ = capacity - 1;
  slot_keys_.assign(capacity, kEmpty);
  slot_cells_.assign(capacity, 0);
  // Keys are unique, so concurrent inserts only race for empty slots; which slot a key ends up in may
  // depend on timing, but every lookup answers the same.
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, keys.size(), 1 << 14), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t c = r.begin(); c != r.end(); ++c) {
      for (std::uint64_t s = slotOf(keys[c]);; s = (s + 1) & mask_) {
        std::uint64_t expected = kEmpty;
        if (std::atomic_ref<std::uint64_t>(slot_keys_[s]).compare_exchange_strong(expected, keys[c],
                                                                                  std::memory_order_relaxed)) {
          slot_cells_[s] = static_cast<std::uint32_t>(c);
          break;
        }
      }
    }
  });
  // parallel_for's join orders every insert before the lookups that follow the build.
}

}  // namespace rescan::points::detail
