#pragma once
// The point spacing of a scan: the median distance from a point to its nearest other point. Real scans are
// 2-3 cm apart, the synthetic paper preset about 1 cm; the stages whose radii and counts depend on it
// scale with it (docs/stages.md, "Scan density").
#include <cstddef>
#include <span>

#include "engine/core/math.h"

namespace rescan::points {

// Median nearest-other-point distance in metres over every `stride`-th point (stride >= 1), neighbours
// looked for within `max_dist` metres (points with none are left out). 0 for fewer than two points or when
// no measured point has a neighbour. Deterministic. Throws InvalidArgument for stride 0, max_dist <= 0.
double medianSpacing(std::span<const Vec3f> points, std::size_t stride = 1, float max_dist = 0.5f);

// A count of surface points given for scans `count_spacing` metres apart, at `spacing` metres (the same
// surface area): count x (count_spacing / spacing)^2, rounded; a count above 0 stays at least 1, and none
// exceeds 1e15 (a scan of points nanometres apart cannot overflow it). The count as given when either
// spacing is not positive.
std::size_t countAtSpacing(std::size_t count, double count_spacing, double spacing);

// The stride that measures about `samples` points of `n` (at least 1).
inline std::size_t spacingStride(std::size_t n, std::size_t samples = 20000) { return n > samples ? n / samples : 1; }

}  // namespace rescan::points
