#pragma once
// Small operations on placements shared by the passes that finish the arrangement (rescue.h, lookalikes.h,
// carry.h): setting a uid's placement, posed bounding boxes and their overlap, yaw differences; and the
// last of those passes, the evidence a move needs.
#include <cstdint>
#include <vector>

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

// A move needs evidence at its new place (docs/arrangement.md, "Moves need evidence"): a dynamic object
// placed away from its previous pose (beyond unmoved_distance / unmoved_yaw), or placed with none, on a
// score below `min_score` explains next to nothing of the scan there. It is left out: the object is not
// seen this step, keeps its model, and the model update may find it again in a piece of the scan
// (engine/transfer/reidentify.h). Placements at their previous pose are never touched (the stay pass
// decided those).
struct MoveEvidenceParams {
  bool enabled = true;             // off: the placements as they are
  double min_score = 0.25;         // score in [0, 1]: as LookalikeParams::pin_score, a place seen in part
  double unmoved_distance = 0.03;  // metres on the floor; the step sets both from StepParams::unmoved_distance
  double unmoved_yaw = 0.0873;     //   / unmoved_yaw (radians, 5 degrees)
};

struct MoveEvidenceResult {
  Arrangement arrangement;          // `chosen` without the placements left out
  std::vector<Placement> left_out;  // those placements, in `chosen`'s order
};

// Deterministic. Throws InvalidArgument for a uid the model lacks or bad parameters.
MoveEvidenceResult requireMoveEvidence(const TemporalModel& model, const Arrangement& previous, const Arrangement& chosen,
                                       const MoveEvidenceParams& params = {});

}  // namespace rescan::arrange
