// Median point spacing; see spacing.h.
#include "engine/points/spacing.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "engine/core/error.h"
#include "engine/points/grid_index.h"

namespace rescan::points {

double medianSpacing(std::span<const Vec3f> points, std::size_t stride, float max_dist) {
  if (stride == 0) throw InvalidArgument("medianSpacing: stride must be >= 1");
  if (!(max_dist > 0.f)) throw InvalidArgument("medianSpacing: max_dist must be > 0");
  if (points.size() < 2) return 0.0;
  const GridIndex index(points, 0.05f);
  std::vector<double> nn;
  std::vector<Neighbor> out;
  for (std::size_t i = 0; i < points.size(); i += stride) {
    index.knn(points[i], 2, max_dist, out);
    if (out.size() == 2) nn.push_back(std::sqrt(static_cast<double>(out[1].dist2)));
  }
  if (nn.empty()) return 0.0;
  const auto mid = nn.begin() + static_cast<std::ptrdiff_t>(nn.size() / 2);
  std::nth_element(nn.begin(), mid, nn.end());
  if (nn.size() % 2 == 1) return *mid;
  const double hi = *mid;
  return 0.5 * (hi + *std::max_element(nn.begin(), mid));
}

}  // namespace rescan::points
