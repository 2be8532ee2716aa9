// Sanity of a scan's units and up axis (room_check.h).
#include "engine/points/room_check.h"

#include <algorithm>
#include <cstdio>

#include "engine/core/error.h"

namespace rescan::points {
namespace {

std::string metres(double v) {
  char b[64];
  std::snprintf(b, sizeof b, v >= 100 ? "%.0f m" : "%.3g m", v);
  return b;
}

struct Ends {
  double low = 0.0, high = 0.0;  // share of the points in the slab at each end
};

}  // namespace

RoomCheck checkRoom(const PointCloud& cloud, const RoomCheckParams& p) {
  RoomCheck r;
  if (cloud.empty()) return r;
  const Aabb box = bounds(cloud);
  const Vec3f size = box.size();
  const double extent = static_cast<double>(size.maxCoeff());
  if (!(extent <= p.max_extent)) {
    r.ok = false;
    r.problem = "the scan is " + metres(extent) + " across, wider than any room (" + metres(p.max_extent) + "); ";
    if (extent / 1000.0 <= p.max_extent && extent / 1000.0 >= 0.5) r.problem += "it looks like millimetres: use --scale 0.001";
    else if (extent / 100.0 <= p.max_extent && extent / 100.0 >= 0.5) r.problem += "it looks like centimetres: use --scale 0.01";
    else r.problem += "wrong units? give --scale (metres per file unit)";
    return r;
  }
  if (!p.check_up || cloud.size() < p.min_points_up) return r;
  Ends ends[3];
  for (const auto& q : cloud.positions)
    for (int a = 0; a < 3; ++a) {
      if (q[a] <= box.min[a] + p.slab) ends[a].low += 1.0;
      if (q[a] >= box.max[a] - p.slab) ends[a].high += 1.0;
    }
  const double n = static_cast<double>(cloud.size());
  for (auto& e : ends) e.low /= n, e.high /= n;
  auto floorLow = [&](const Ends& e) { return e.low >= p.floor_fraction && e.high <= p.opposite_ratio * e.low; };
  auto floorHigh = [&](const Ends& e) { return e.high >= p.floor_fraction && e.low <= p.opposite_ratio * e.high; };
  auto walls = [&](const Ends& e) { return e.low >= p.wall_fraction && e.high >= p.wall_fraction; };
  const Ends& y = ends[1];
  const Ends& z = ends[2];
  if (floorLow(y) || !walls(y)) return r;
  if (floorLow(z)) {
    r.ok = false;
    r.problem = "the floor is at the low end of z, not of y: it looks Z-up: use --up z";
  } else if (floorHigh(z)) {
    r.ok = false;
    r.problem = "the floor is at the high end of z, not at the low end of y: it looks Y-up: use --up y";
  }
  return r;
}

void requireRoom(const PointCloud& cloud, const std::string& path, const RoomCheckParams& params) {
  const RoomCheck r = checkRoom(cloud, params);
  if (!r.ok) throw IoError(path + ": " + r.problem);
}

}  // namespace rescan::points
