// GridIndex: points bucketed into cubic cells; a query visits the cells its bounding box meets and tests
// every point in them, so answers are exact. Cell lookup is an open-addressing hash for small boxes (asked
// once per run of consecutive non-empty cells of a row) and a binary search per x-row (rows are contiguous
// key runs) or a linear sweep over the cells for large ones, so a query never costs more than a pass over
// the non-empty cells, however far apart the points are.
#include "engine/points/grid_index.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "engine/core/error.h"

namespace rescan::points {
namespace {

void checkQuery(const char* fn, const Vec3f& q, float r) {
  if (!(r >= 0.f)) throw InvalidArgument(std::string("GridIndex::") + fn + ": distance must be >= 0, got " + std::to_string(r));
  if (!q.allFinite()) throw InvalidArgument(std::string("GridIndex::") + fn + ": query point is not finite");
}

}  // namespace

GridIndex::GridIndex(std::span<const Vec3f> points, float cell) {
  if (!(cell > 0.f) || !std::isfinite(cell))
    throw InvalidArgument("GridIndex: cell must be positive and finite, got " + std::to_string(cell));
  if (points.size() > std::numeric_limits<std::uint32_t>::max() - 1u)
    throw InvalidArgument("GridIndex: " + std::to_string(points.size()) + " points exceed 2^32-1");
  cell_ = cell;
  inv_cell_ = 1.f / cell;
  cell_begin_.push_back(0);
  if (points.empty()) return;
  layout_ = detail::makeLayout(points, cell, "GridIndex");
  detail::SortedCells sorted = detail::sortByCell(points, layout_);
  keys_ = std::move(sorted.keys);
  cell_begin_ = std::move(sorted.begin);
  order_ = std::move(sorted.order);
  points_.resize(points.size());
  for (std::size_t j = 0; j < order_.size(); ++j) points_[j] = points[order_[j]];
  box_ = boundsOf(points);
  hash_.build(keys_);
}

GridIndex GridIndex::forRadius(std::span<const Vec3f> points, float radius, double occupancy) {
  if (!(occupancy > 0.0) || !std::isfinite(occupancy))
    throw InvalidArgument("GridIndex::forRadius: occupancy must be positive and finite, got " + std::to_string(occupancy));
  GridIndex coarse(points, radius);
  const double occ = coarse.cellCount() > 0 ? static_cast<double>(coarse.size()) / static_cast<double>(coarse.cellCount()) : 0.0;
  if (occ <= 2.0 * occupancy) return coarse;
  const float cell = std::max(0.25f * radius, radius * static_cast<float>(std::sqrt(occupancy / occ)));
  // A finer grid must still fit the cell keys (2^21 cells an axis); dense points with a far outlier keep
  // the coarse one rather than throw where it did not.
  const Vec3f extent = coarse.box_.max - coarse.box_.min;
  if (static_cast<double>(extent.maxCoeff()) / static_cast<double>(cell) >= static_cast<double>(1u << 20)) return coarse;
  return GridIndex(points, cell);
}

GridIndex GridIndex::forNearest(std::span<const Vec3f> points, float max_dist, double occupancy) {
  return forRadius(points, 2.0f * max_dist, occupancy);
}

std::size_t GridIndex::size() const { return points_.size(); }
float GridIndex::cell() const { return cell_; }
std::size_t GridIndex::cellCount() const { return keys_.size(); }

bool GridIndex::cellBox(const Vec3f& q, double r, std::int64_t lo[3], std::int64_t hi[3]) const {
  if (keys_.empty()) return false;
  for (int a = 0; a < 3; ++a) {
    const double l = (static_cast<double>(q[a]) - r - layout_.origin[a]) * layout_.inv_cell;
    const double h = (static_cast<double>(q[a]) + r - layout_.origin[a]) * layout_.inv_cell;
    const double top = static_cast<double>(layout_.dims[a] - 1);
    if (h < 0.0 || l >= top + 1.0) return false;
    lo[a] = static_cast<std::int64_t>(std::floor(std::max(l, 0.0)));
    hi[a] = static_cast<std::int64_t>(std::floor(std::min(h, top)));
  }
  return true;
}

template <typename Visit>
void GridIndex::forEachCell(const std::int64_t lo[3], const std::int64_t hi[3], Visit&& visit) const {
  const double nx = static_cast<double>(hi[0] - lo[0] + 1);
  const double rows = static_cast<double>(hi[1] - lo[1] + 1) * static_cast<double>(hi[2] - lo[2] + 1);
  const double cells = static_cast<double>(keys_.size());
  if (nx * rows <= 256.0) {
    // A row's cells have consecutive keys, and the cells are numbered in key order: once one cell of the
    // row is found, the next non-empty one is the next cell number if its key is the next key, and the
    // hash is asked only after a gap.
    for (std::int64_t z = lo[2]; z <= hi[2]; ++z)
      for (std::int64_t y = lo[1]; y <= hi[1]; ++y) {
        std::int64_t c = -1;
        for (std::int64_t x = lo[0]; x <= hi[0]; ++x) {
          const std::uint64_t key = layout_.key(x, y, z);
          if (c >= 0 && static_cast<std::size_t>(c) + 1 < keys_.size() && keys_[static_cast<std::size_t>(c) + 1] == key) ++c;
          else c = hash_.find(key);
          if (c >= 0) visit(static_cast<std::size_t>(c));
        }
      }
  } else if (rows * (std::log2(cells) + 1.0) < cells) {
    for (std::int64_t z = lo[2]; z <= hi[2]; ++z) {
      for (std::int64_t y = lo[1]; y <= hi[1]; ++y) {
        const std::uint64_t last = layout_.key(hi[0], y, z);
        auto it = std::lower_bound(keys_.begin(), keys_.end(), layout_.key(lo[0], y, z));
        for (; it != keys_.end() && *it <= last; ++it) visit(static_cast<std::size_t>(it - keys_.begin()));
      }
    }
  } else {
    for (std::size_t c = 0; c < keys_.size(); ++c) {
      const auto xyz = layout_.decode(keys_[c]);
      if (xyz[0] >= lo[0] && xyz[0] <= hi[0] && xyz[1] >= lo[1] && xyz[1] <= hi[1] && xyz[2] >= lo[2] && xyz[2] <= hi[2])
        visit(c);
    }
  }
}

void GridIndex::gather(const Vec3f& q, float r, std::vector<Neighbor>& out) const {
  const float r2 = r * r;
  // Pad the cell box so float rounding in the distance test can never admit a point outside it.
  const double pad = static_cast<double>(r) * (1.0 + 1e-5) + 1e-9;
  std::int64_t lo[3], hi[3];
  if (!cellBox(q, pad, lo, hi)) return;
  forEachCell(lo, hi, [&](std::size_t c) {
    for (std::uint32_t j = cell_begin_[c], e = cell_begin_[c + 1]; j < e; ++j) {
      const float d2 = (points_[j] - q).squaredNorm();
      if (d2 <= r2) out.push_back({order_[j], d2});
    }
  });
}

void GridIndex::radiusUnsorted(const Vec3f& q, float r, std::vector<Neighbor>& out) const {
  checkQuery("radius", q, r);
  out.clear();
  gather(q, r, out);
}

void GridIndex::radius(const Vec3f& q, float r, std::vector<Neighbor>& out) const {
  radiusUnsorted(q, r, out);
  std::sort(out.begin(), out.end(), closer);
}

// The growing search of knn and nearest: the cells meeting the box [q - r, q + r] hold every point
// closer than g, the distance from q to their boundary (g >= r; infinite on a side where they reach the end
// of the grid). Hands found.add(index, d2) the points within min(g, max_dist); when it holds at least k of
// them, the k nearest are among them; otherwise r grows. `found` also has clear() and size().
template <typename Found>
void GridIndex::search(const Vec3f& q, std::size_t k, float max_dist, Found& found) const {
  double r = std::min(static_cast<double>(cell_), static_cast<double>(max_dist));
  for (;;) {
    found.clear();
    std::int64_t lo[3], hi[3];
    if (!cellBox(q, r * (1.0 + 1e-5) + 1e-9, lo, hi)) {  // padded so that g >= r despite rounding
      if (r >= static_cast<double>(max_dist)) return;
      r *= 2.0;  // the query is off the grid: grow until the box reaches it (or max_dist stops us)
      continue;
    }
    double g = std::numeric_limits<double>::infinity();
    for (int a = 0; a < 3; ++a) {
      const double qa = static_cast<double>(q[a]) - layout_.origin[a];
      if (lo[a] > 0) g = std::min(g, qa - static_cast<double>(lo[a]) * layout_.cell);
      if (hi[a] < layout_.dims[a] - 1) g = std::min(g, static_cast<double>(hi[a] + 1) * layout_.cell - qa);
    }
    // Shrink g a little so float rounding in d2 can never admit a point from an unvisited cell.
    const bool complete = g >= static_cast<double>(max_dist);
    const float limit2 = complete ? max_dist * max_dist : static_cast<float>(g * g * (1.0 - 1e-5));
    forEachCell(lo, hi, [&](std::size_t c) {
      for (std::uint32_t j = cell_begin_[c], e = cell_begin_[c + 1]; j < e; ++j) {
        const float d2 = (points_[j] - q).squaredNorm();
        if (d2 <= limit2) found.add(order_[j], d2);
      }
    });
    if (complete || found.size() >= k || r >= static_cast<double>(max_dist)) return;
    r = std::min(2.0 * r, static_cast<double>(max_dist));
  }
}

void GridIndex::knn(const Vec3f& q, std::size_t k, float max_dist, std::vector<Neighbor>& out) const {
  checkQuery("knn", q, max_dist);
  out.clear();
  if (k == 0 || points_.empty()) return;
  struct All {
    std::vector<Neighbor>& out;
    void clear() { out.clear(); }
    void add(std::uint32_t index, float d2) { out.push_back({index, d2}); }
    std::size_t size() const { return out.size(); }
  } all{out};
  search(q, k, max_dist, all);
  if (out.size() > k) {
    std::nth_element(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(k - 1), out.end(), closer);
    out.resize(k);
  }
  std::sort(out.begin(), out.end(), closer);
}

bool GridIndex::nearest(const Vec3f& q, float max_dist, Neighbor& out) const {
  checkQuery("nearest", q, max_dist);
  if (points_.empty()) return false;
  struct Best {  // the least (dist2, index) seen, without collecting the others
    Neighbor best;
    std::size_t count = 0;
    void clear() { count = 0; }
    void add(std::uint32_t index, float d2) {
      if (count++ == 0 || closer({index, d2}, best)) best = {index, d2};
    }
    std::size_t size() const { return count; }
  } found;
  search(q, 1, max_dist, found);
  if (found.count == 0) return false;
  out = found.best;
  return true;
}

bool GridIndex::anyWithin(const Vec3f& q, float r) const {
  checkQuery("anyWithin", q, r);
  if (points_.empty()) return false;
  const float r2 = r * r;
  const double pad = static_cast<double>(r) * (1.0 + 1e-5) + 1e-9;  // as gather
  std::int64_t lo[3], hi[3];
  if (!cellBox(q, pad, lo, hi)) return false;
  bool hit = false;
  forEachCell(lo, hi, [&](std::size_t c) {
    for (std::uint32_t j = cell_begin_[c], e = cell_begin_[c + 1]; j < e && !hit; ++j) hit = (points_[j] - q).squaredNorm() <= r2;
  });
  return hit;
}

double shareNear(const GridIndex& index, std::span<const Vec3f> pts, const Pose& pose, float distance, std::size_t max_looked) {
  const std::size_t stride = std::max<std::size_t>(1, pts.size() / std::max<std::size_t>(1, max_looked));
  std::size_t hit = 0, looked = 0;
  for (std::size_t i = 0; i < pts.size(); i += stride, ++looked) hit += index.anyWithin(pose.apply(pts[i]), distance);
  return looked ? static_cast<double>(hit) / static_cast<double>(looked) : 0.0;
}

}  // namespace rescan::points
