// Median point spacing; see spacing.h.
#include "engine/points/spacing.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "engine/core/error.h"
#include "engine/points/grid_index.h"

namespace rescan::points {

std::size_t countAtSpacing(std::size_t count, double count_spacing, double spacing) {
  if (!(count_spacing > 0.0) || !(spacing > 0.0) || count == 0) return count;
  const double scaled = static_cast<double>(count) * std::pow(count_spacing / spacing, 2.0);
  return static_cast<std::size_t>(std::clamp(std::round(scaled), 1.0, 1e15));
}

double medianSpacing(std::span<const Vec3f> points, std::size_t stride, float max_dist) {
  if (stride == 0) throw InvalidArgument("medianSpacing: stride must be >= 1");
  if (!(max_dist > 0.f)) throw InvalidArgument("medianSpacing: max_dist must be > 0");
  if (points.size() < 2) return 0.0;
  const auto index = GridIndex::forRadius(points, 0.05f);
  // The queries in parallel, each into its own slot (-1: no neighbour within max_dist), then gathered in
  // order: the same list, and so the same median, on any thread count.
  const std::size_t queries = (points.size() + stride - 1) / stride;
  std::vector<double> slot(queries, -1.0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, queries, 256), [&](const tbb::blocked_range<std::size_t>& r) {
    std::vector<Neighbor> out;
    for (std::size_t q = r.begin(); q != r.end(); ++q) {
      index.knn(points[q * stride], 2, max_dist, out);
      if (out.size() == 2) slot[q] = std::sqrt(static_cast<double>(out[1].dist2));
    }
  });
  std::vector<double> nn;
  nn.reserve(queries);
  for (const double d : slot)
    if (d >= 0.0) nn.push_back(d);
  if (nn.empty()) return 0.0;
  const auto mid = nn.begin() + static_cast<std::ptrdiff_t>(nn.size() / 2);
  std::nth_element(nn.begin(), mid, nn.end());
  if (nn.size() % 2 == 1) return *mid;
  const double hi = *mid;
  return 0.5 * (hi + *std::max_element(nn.begin(), mid));
}

}  // namespace rescan::points
