// Statistics of a labelled scan (scan_stats.h).
#include "engine/synth/scan_stats.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <vector>

#include "engine/core/error.h"
#include "engine/points/spacing.h"

namespace rescan::synth {
namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const std::size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  const double hi = v[mid];
  if (v.size() % 2) return hi;
  const double lo = *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid));
  return 0.5 * (lo + hi);
}

}  // namespace

ScanStats scanStatistics(const PointCloud& cloud, const ScanStatsParams& params) {
  if (!cloud.hasClasses() || !cloud.hasInstances()) throw InvalidArgument("scanStatistics: the cloud needs class and instance labels");
  if (params.spacing_stride == 0) throw InvalidArgument("scanStatistics: spacing_stride must be >= 1");
  ScanStats s;
  s.points = cloud.size();
  if (cloud.empty()) return s;

  std::map<std::int32_t, std::map<std::int32_t, std::uint64_t>> by_instance;  // instance -> class votes
  std::set<std::int32_t> classes;
  std::size_t unannotated = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const std::int32_t c = cloud.class_id[i], inst = cloud.instance_id[i];
    if (c > 0) classes.insert(c);
    if (c == 0 && inst == kNoInstance) ++unannotated;
    if (inst != kNoInstance) ++by_instance[inst][c];
  }
  s.classes = classes.size();
  s.unannotated_share = static_cast<double>(unannotated) / static_cast<double>(cloud.size());
  std::vector<double> sizes;
  std::size_t small = 0;
  for (const auto& [inst, votes] : by_instance) {
    std::int32_t cls = 0;
    std::uint64_t best = 0, total = 0;
    for (const auto& [c, n] : votes) {
      total += n;
      if (n > best) best = n, cls = c;
    }
    if (cls == 1 || cls == 2 || cls == 0) continue;
    sizes.push_back(static_cast<double>(total));
    small += total < params.small_object_points;
  }
  s.objects = sizes.size();
  s.small_object_share = sizes.empty() ? 0.0 : static_cast<double>(small) / static_cast<double>(sizes.size());
  s.median_object_points = median(sizes);

  s.median_spacing = points::medianSpacing(cloud.positions, params.spacing_stride);
  return s;
}

}  // namespace rescan::synth
