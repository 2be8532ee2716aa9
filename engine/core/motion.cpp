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

// + 0.0: the identity's yaw is atan2(-0, 1) = -0, which records would write as "-0.0".
FloorPlace FloorPlace::of(const Pose& pose) { return {pose.t.x(), pose.t.z(), pose.yaw() * 180.0 / std::numbers::pi + 0.0}; }

}  // namespace rescan
