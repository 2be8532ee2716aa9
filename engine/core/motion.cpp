// "Moved" and floor places (motion.h).
#include "engine/core/motion.h"

#include <cmath>
#include <numbers>

namespace rescan {

double yawDelta(const Pose& a, const Pose& b) {
  double d = b.yaw() - a.yaw();
  while (d > std::numbers::pi) d -= 2 * std::numbers::pi;
  while (d <= -std::numbers::pi) d += 2 * std::numbers::pi;
  return d;
}

bool MotionTolerance::moved(const Pose& a, const Pose& b) const { return moved(a.floorDistanceTo(b), std::abs(yawDelta(a, b))); }

FloorPlace FloorPlace::of(const Pose& pose) { return {pose.t.x(), pose.t.z(), pose.yaw() * 180.0 / std::numbers::pi}; }

}  // namespace rescan
