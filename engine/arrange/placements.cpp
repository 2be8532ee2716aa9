// Operations on placements shared by the passes after the arrangement; see placements.h.
#include "engine/arrange/placements.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "engine/core/error.h"
#include "engine/core/log.h"

namespace rescan::arrange {

bool withinMotion(const Pose& a, const Pose& b, double distance, double yaw) {
  return !MotionTolerance{.distance = distance, .yaw = yaw}.moved(a, b);
}

const ObjectModel& objectOf(const TemporalModel& model, std::int32_t uid, const char* fn) {
  const ObjectModel* o = model.find(uid);
  if (!o) throw InvalidArgument(std::string(fn) + ": the arrangement places uid " + std::to_string(uid) +
                                " which the model lacks");
  return *o;
}

// Sets uid's placement in `a`: replaces it, or appends it and sorts the placements by uid.
void place(Arrangement& a, std::int32_t uid, const Pose& pose, double score) {
  for (Placement& p : a.placements)
    if (p.uid == uid) {
      p.pose = pose;
      p.score = score;
      return;
    }
  a.placements.push_back({uid, pose, score});
  std::sort(a.placements.begin(), a.placements.end(), [](const Placement& x, const Placement& y) { return x.uid < y.uid; });
}

// The posed bounding box of an object's geometry, shrunk by `contact` per side (boxes that merely touch,
// a lamp on a night stand, do not overlap).
Aabb posedBox(const ObjectModel& o, const Pose& pose, double contact) {
  Aabb b = bounds(transformed(o.geometry, pose));
  const Vec3f c = Vec3f::Constant(static_cast<float>(contact));
  b.min += c;
  b.max -= c;
  return b;
}

namespace {

double boxVolume(const Aabb& b) {
  const Vec3f s = (b.max - b.min).cwiseMax(Vec3f::Zero());
  return static_cast<double>(s.x()) * s.y() * s.z();
}

}  // namespace

// The volume two boxes share, as a fraction of b's.
double boxCover(const Aabb& a, const Aabb& b) {
  const double v = boxVolume({a.min.cwiseMax(b.min), a.max.cwiseMin(b.max)});
  const double vb = boxVolume(b);
  return vb > 0.0 ? v / vb : 0.0;
}

// The volume two boxes share, as a fraction of the smaller one's: the larger of the two covers (a box of no
// volume shares none).
double boxOverlap(const Aabb& a, const Aabb& b) { return std::max(boxCover(a, b), boxCover(b, a)); }

MoveEvidenceResult requireMoveEvidence(const TemporalModel& model, const Arrangement& previous, const Arrangement& chosen,
                                       const MoveEvidenceParams& params) {
  if (!(params.min_score >= 0.0 && params.min_score <= 1.0) || !(params.unmoved_distance >= 0.0) ||
      !(params.unmoved_yaw >= 0.0) || !std::isfinite(params.unmoved_distance) || !std::isfinite(params.unmoved_yaw))
    throw InvalidArgument("requireMoveEvidence: min_score must be in [0, 1], unmoved_distance and unmoved_yaw finite and >= 0");
  MoveEvidenceResult res;
  res.arrangement = chosen;
  if (!params.enabled) return res;
  std::erase_if(res.arrangement.placements, [&](const Placement& p) {
    const ObjectModel& o = objectOf(model, p.uid, "requireMoveEvidence");
    if (model.isStatic(o) || p.score >= params.min_score) return false;
    const Placement* before = previous.find(p.uid);
    if (before && withinMotion(before->pose, p.pose, params.unmoved_distance, params.unmoved_yaw)) return false;
    log::debug("requireMoveEvidence: uid ", p.uid, " placed away from its previous pose on score ", p.score, ": left out");
    res.left_out.push_back(p);
    return true;
  });
  return res;
}

}  // namespace rescan::arrange
