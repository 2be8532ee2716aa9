#pragma once
// GridIndex: uniform-grid spatial index over a point set, for radius and k-nearest queries at a fixed
// scale (neighbourhoods of a few centimetres). Built once, then queried read-only from many threads.
// Answers are exact (brute force over the cells the query sphere touches) and deterministic: ties in
// distance are broken by point index.
#include <cstdint>
#include <span>
#include <vector>

#include "engine/core/math.h"

namespace rescan::points {

struct Neighbor {
  std::uint32_t index = 0;  // into the indexed point set
  float dist2 = 0.f;        // squared distance, m^2
};

class GridIndex {
 public:
  // `cell` in metres, > 0; queries are fastest for radii up to about one cell.
  // Throws InvalidArgument for a non-positive cell or more than 2^32-1 points.
  GridIndex(std::span<const Vec3f> points, float cell);

  std::size_t size() const;
  float cell() const;
  // Points within `radius` of q (inclusive), sorted by (dist2, index). Clears `out` first.
  void radius(const Vec3f& q, float radius, std::vector<Neighbor>& out) const;
  // Up to k nearest points within `max_dist`, sorted by (dist2, index). Clears `out` first.
  void knn(const Vec3f& q, std::size_t k, float max_dist, std::vector<Neighbor>& out) const;
  // The nearest point within max_dist, or false.
  bool nearest(const Vec3f& q, float max_dist, Neighbor& out) const;

 private:
  // Implementation detail; see grid_index.cpp.
  std::vector<Vec3f> points_;
  float cell_ = 0.f;
  float inv_cell_ = 0.f;
  std::vector<std::uint64_t> keys_;         // sorted cell keys, one per non-empty cell
  std::vector<std::uint32_t> cell_begin_;   // start of each cell's range in order_ (size keys_+1)
  std::vector<std::uint32_t> order_;        // point indices grouped by cell
};

}  // namespace rescan::points
