#pragma once
// Small operations on placements shared by the passes that finish the arrangement (rescue.h, lookalikes.h,
// carry.h): setting a uid's placement, posed bounding boxes and their overlap, yaw differences.
#include <cstdint>

#include "engine/core/math.h"
#include "engine/core/motion.h"
#include "engine/core/model.h"

namespace rescan::arrange {

using ::rescan::yawDelta;  // engine/core/motion.h

// Whether b is within `distance` metres on the floor and `yaw` radians of a: not MotionTolerance::moved
// (engine/core/motion.h) with StepParams::unmoved_distance / unmoved_yaw, the one "unmoved" test of the
// passes, transfer and the change report.
bool withinMotion(const Pose& a, const Pose& b, double distance, double yaw);

// The model's object `uid`; InvalidArgument naming `fn` when the model lacks it.
const ObjectModel& objectOf(const TemporalModel& model, std::int32_t uid, const char* fn);

// Sets uid's placement in `a`: replaces it, or appends it and sorts the placements by uid.
void place(Arrangement& a, std::int32_t uid, const Pose& pose, double score);

// The posed bounding box of an object's geometry, shrunk by `contact` metres per side (boxes that merely
// touch, a lamp on a night stand, do not overlap).
Aabb posedBox(const ObjectModel& o, const Pose& pose, double contact);

// The volume two boxes share, as a fraction of the smaller one's (0 when they share none).
double boxOverlap(const Aabb& a, const Aabb& b);
// The volume two boxes share, as a fraction of b's (0 when b has no volume).
double boxCover(const Aabb& a, const Aabb& b);

}  // namespace rescan::arrange
