#pragma once
// Statistics of a labelled scan that tell how hard it is to segment: its size, point spacing, how many
// annotated objects and classes it holds, how small they are, how much of it nobody annotated. The
// cluttered presets are tuned to match real annotated rescans on these (docs/truth_format.md).
#include <cstddef>
#include <cstdint>

#include "engine/core/point_cloud.h"

namespace rescan::synth {

struct ScanStatsParams {
  std::uint64_t small_object_points = 300;  // objects with fewer points count as small
  std::size_t spacing_stride = 1;           // measure the spacing at every n-th point (>= 1)
};

struct ScanStats {
  std::size_t points = 0;
  double median_spacing = 0.0;        // metres: median distance from a point to its nearest other point
  std::size_t objects = 0;            // annotated instances with points, walls (1) and floor (2) left out
  std::size_t classes = 0;            // classes > 0 with points (walls and floor included)
  double small_object_share = 0.0;    // share of those objects under small_object_points points
  double median_object_points = 0.0;  // median points of those objects
  double unannotated_share = 0.0;     // share of points with class 0 and no instance
};

// Throws InvalidArgument when the cloud lacks class or instance labels or spacing_stride is 0.
ScanStats scanStatistics(const PointCloud& cloud, const ScanStatsParams& params = {});

}  // namespace rescan::synth
