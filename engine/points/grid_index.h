#pragma once
// GridIndex: uniform-grid spatial index over a point set, for radius and k-nearest queries at a fixed
// scale (neighbourhoods of a few centimetres). Built once, then queried read-only from many threads.
// Answers are exact (brute force over the cells the query sphere touches) and deterministic: ties in
// distance are broken by point index.
#include <cstdint>
#include <span>
#include <vector>

#include "engine/core/math.h"
#include "engine/points/cell_grid.h"

namespace rescan::points {

struct Neighbor {
  std::uint32_t index = 0;  // into the indexed point set
  float dist2 = 0.f;        // squared distance, m^2
};

// The order of every answer below: nearer first, ties by the lower index (a total order on one point set).
inline bool closer(const Neighbor& a, const Neighbor& b) {
  return a.dist2 < b.dist2 || (a.dist2 == b.dist2 && a.index < b.index);
}

class GridIndex {
 public:
  // `cell` in metres, > 0; queries are fastest for radii up to about one cell.
  // Throws InvalidArgument for a non-positive cell or more than 2^32-1 points, and for a non-finite
  // coordinate or an extent wider than 2^21 cells on an axis (rather than overflow the cell keys).
  // Duplicate points are kept (each is its own neighbour). An empty point set answers every query empty.
  GridIndex(std::span<const Vec3f> points, float cell);
  // An index for queries up to `radius`: the cell is `radius`, made finer (down to radius / 4) where the
  // points are so dense that a non-empty cell would hold more than about `occupancy` of them on average
  // (a surface's occupancy grows with the square of the cell). Answers are those of any cell; only the
  // cost changes, so a query's cost stays about the same however dense the scan (docs/stages.md,
  // "Scan density"). Throws as the constructor does, and for a non-positive occupancy.
  static GridIndex forRadius(std::span<const Vec3f> points, float radius, double occupancy = 8.0);
  // An index for nearest() queries up to `max_dist` (and knn(), radius() that sort their answer): cells
  // of twice max_dist, so that a query's box meets 8 cells rather than 27 (bench_points,
  // BM_GridIndexNearestCell), made finer where dense as forRadius does. Not for radiusUnsorted(), whose
  // order follows the cells.
  static GridIndex forNearest(std::span<const Vec3f> points, float max_dist, double occupancy = 8.0);

  std::size_t size() const;
  float cell() const;
  // Number of non-empty cells (size() / cellCount() is the mean occupancy).
  std::size_t cellCount() const;
  // Every point index once, grouped by cell: a spatially coherent order in which to run one query per
  // point (consecutive queries then hit the same cells, which is several times faster than input order).
  std::span<const std::uint32_t> cellOrder() const { return order_; }
  // Points within `radius` of q (inclusive), sorted by (dist2, index). Clears `out` first.
  void radius(const Vec3f& q, float radius, std::vector<Neighbor>& out) const;
  // The same points in the index's own order (cells, then ascending index): deterministic, but not sorted
  // by distance. For callers that only sum over the neighbourhood, where the sort would cost as much as the
  // search. Clears `out` first.
  void radiusUnsorted(const Vec3f& q, float radius, std::vector<Neighbor>& out) const;
  // Up to k nearest points within `max_dist`, sorted by (dist2, index). Clears `out` first.
  void knn(const Vec3f& q, std::size_t k, float max_dist, std::vector<Neighbor>& out) const;
  // The nearest point within max_dist, or false (ties: the lowest index).
  // All queries: max_dist / radius may be +infinity; a negative or NaN one, or a non-finite q, throws
  // InvalidArgument.
  bool nearest(const Vec3f& q, float max_dist, Neighbor& out) const;
  // Whether any point lies within `radius` of q (inclusive): nearest()'s answer without its search for the
  // least, stopping at the first point found (a coarse test over dense cells meets hundreds per query).
  bool anyWithin(const Vec3f& q, float radius) const;

 private:
  // The cells [lo, hi] (inclusive, per axis) that meet the box [q - r, q + r]; false when none do.
  bool cellBox(const Vec3f& q, double r, std::int64_t lo[3], std::int64_t hi[3]) const;
  // Calls visit(cell number) for every non-empty cell in [lo, hi].
  template <typename Visit>
  void forEachCell(const std::int64_t lo[3], const std::int64_t hi[3], Visit&& visit) const;
  // The growing cell search shared by knn and nearest (grid_index.cpp).
  template <typename Found>
  void search(const Vec3f& q, std::size_t k, float max_dist, Found& found) const;
  // Appends the points within `radius` of q to `out`, unsorted.
  void gather(const Vec3f& q, float radius, std::vector<Neighbor>& out) const;

  std::vector<Vec3f> points_;               // the indexed points in cell order: points_[j] is input point order_[j]
  float cell_ = 0.f;
  float inv_cell_ = 0.f;
  detail::CellLayout layout_;
  Aabb box_;                                // bounds of the points
  std::vector<std::uint64_t> keys_;         // sorted cell keys, one per non-empty cell
  std::vector<std::uint32_t> cell_begin_;   // start of each cell's range in order_ (size keys_+1)
  std::vector<std::uint32_t> order_;        // point indices grouped by cell, ascending within a cell
  detail::CellHash hash_;                   // cell key -> cell number
};

// The share of `pts` that `pose` puts within `distance` of a point of `index`, looking at most `max_looked`
// of them (evenly strided); 0 for no points. (A posed model against a scan, or against a piece of one.)
double shareNear(const GridIndex& index, std::span<const Vec3f> pts, const Pose& pose, float distance,
                 std::size_t max_looked = 2000);

}  // namespace rescan::points
