#pragma once
// Is this cloud an indoor room in metres, Y-up? Checked on every scan a command reads, before any grid or
// neighbourhood is built, so that a scan in other units fails in milliseconds with the likely cause
// instead of allocating gigabytes (docs/cli.md, "Units and up axis").
//   - extent: no room is wider than `max_extent`; a larger one that fits after dividing by 1000 or 100
//     "looks like millimetres: use --scale 0.001" (or centimetres, 0.01);
//   - up axis: a room scan has its floor at the bottom: a dense slab at the low end of y and little at the
//     high end (no ceiling, or a sparse one), while the horizontal axes have walls at both ends. When y
//     has no floor but walls at both ends and z has the floor signature, the file is Z-up ("use --up z");
//     z with the floor at its high end is a Y-up file read with --up z ("use --up y").
#include <cstddef>
#include <string>

#include "engine/core/point_cloud.h"

namespace rescan::points {

struct RoomCheckParams {
  double max_extent = 200.0;        // metres: the widest room accepted on any axis
  bool check_up = true;             // false: trust the caller's up axis (given explicitly)
  std::size_t min_points_up = 1000; // fewer points: the up axis is not judged
  double slab = 0.10;               // metres: thickness of the slab at each end of an axis
  double floor_fraction = 0.15;     // a floor slab holds at least this share of the points ...
  double opposite_ratio = 0.25;     // ... and the slab at the other end at most this share of it
  double wall_fraction = 0.05;      // a wall slab holds at least this share of the points
};

struct RoomCheck {
  bool ok = true;
  std::string problem;  // one line without the path, e.g. "looks like millimetres: use --scale 0.001"
};

// What is wrong with `cloud` as a room scan (nothing for an empty cloud).
RoomCheck checkRoom(const PointCloud& cloud, const RoomCheckParams& params = {});
// Throws IoError "<path>: <problem>" when checkRoom finds one.
void requireRoom(const PointCloud& cloud, const std::string& path, const RoomCheckParams& params = {});

}  // namespace rescan::points
