#pragma once
// "Moved" and where an object stands on the floor: the definitions that the step records' change report,
// the passes that keep objects in place, the change report's scoring against the truth and the changes
// picture share (docs/run_format.md, "Changes").
#include "engine/core/math.h"

namespace rescan {

// b's yaw minus a's, wrapped to (-pi, pi], radians.
double yawDelta(const Pose& a, const Pose& b);

// "Moved", the one tolerance: a pose moved when it lies more than `distance` metres from the other on the
// floor (x-z) or is turned by more than `yaw` radians about +Y; within both it is unmoved.
struct MotionTolerance {
  double distance = 0.03;  // metres on the floor
  double yaw = 0.0873;     // radians (5 degrees)
  bool moved(double floor_distance, double abs_yaw) const { return floor_distance > distance || abs_yaw > yaw; }
  bool moved(const Pose& a, const Pose& b) const;
};

// Where a pose puts an object on the floor: its frame's origin (x, z) in metres and its yaw in degrees,
// in (-180, 180]. What the change report lists as an object's "from" and "to".
struct FloorPlace {
  double x = 0.0, z = 0.0, yaw_deg = 0.0;
  static FloorPlace of(const Pose& pose);
  bool operator==(const FloorPlace&) const = default;
};

}  // namespace rescan
