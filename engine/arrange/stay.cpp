// Objects that stayed; see stay.h.
#include "engine/arrange/stay.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "engine/arrange/placements.h"
#include "engine/core/error.h"
#include "engine/core/log.h"

namespace rescan::arrange {

namespace {

double floorDistance(const Vec3f& a, const Vec3f& b) { return std::hypot(static_cast<double>(a.x() - b.x()), static_cast<double>(a.z() - b.z())); }

bool samePose(const Pose& a, const Pose& b) { return a.floorDistanceTo(b) < 1e-6 && std::abs(yawDelta(a, b)) < 1e-6; }

// The score of the from_history candidate at `pose`, or < 0 when the proposals have none.
double historyScore(const ObjectProposals& op, const Pose& pose) {
  for (const PoseCandidate& pc : op.candidates)
    if (pc.from_history && samePose(pc.pose, pose)) return pc.score;
  return -1.0;
}

}  // namespace

StayResult keepStayers(const TemporalModel& model, const Arrangement& previous, const Arrangement& chosen,
                       const ProposalSet& proposals, const StayParams& params) {
  const auto bad = [](const std::string& what) { throw InvalidArgument("keepStayers: " + what); };
  const auto unit = [](double v) { return v >= 0.0 && v <= 1.0; };
  if (!unit(params.min_score)) bad("min_score must be in [0, 1]");
  if (!unit(params.tolerance)) bad("tolerance must be in [0, 1]");
  if (!unit(params.in_place_tolerance) || !unit(params.in_place_min_score)) bad("in_place_tolerance and in_place_min_score must be in [0, 1]");
  if (!(params.in_place_distance >= 0.0)) bad("in_place_distance must be >= 0");
  if (!unit(params.absent_min_score)) bad("absent_min_score must be in [0, 1]");
  if (!unit(params.max_overlap)) bad("max_overlap must be in [0, 1]");
  if (!(params.contact >= 0.0) || !std::isfinite(params.contact)) bad("contact must be >= 0");
  if (!(params.unmoved_distance >= 0.0) || !(params.unmoved_yaw >= 0.0)) bad("unmoved_distance and unmoved_yaw must be >= 0");
  StayResult res;
  res.arrangement = chosen;
  if (!params.enabled) return res;

  const auto boxOf = [&](const ObjectModel& o, const Pose& pose) { return posedBox(o, pose, params.contact); };
  std::vector<std::pair<std::int32_t, Aabb>> boxes;  // the placed dynamic objects', kept up to date
  for (const Placement& p : res.arrangement.placements) {
    const ObjectModel& o = objectOf(model, p.uid, "keepStayers");
    if (!model.isStatic(o) && !o.geometry.empty()) boxes.push_back({p.uid, boxOf(o, p.pose)});
  }
  // Objects at their previous pose stood beside this one before: only one that moved here occupies its place.
  const auto atPreviousPose = [&](std::int32_t uid) {
    const Placement* was = previous.find(uid);
    const Placement* is = res.arrangement.find(uid);
    return was && is && samePose(was->pose, is->pose);
  };
  const auto boxFor = [&](std::int32_t uid) -> const Aabb* {
    for (const auto& ob : boxes)
      if (ob.first == uid) return &ob.second;
    return nullptr;
  };
  const auto setBox = [&](std::int32_t uid, const Aabb& b) {
    for (auto& ob : boxes)
      if (ob.first == uid) {
        ob.second = b;
        return;
      }
    boxes.push_back({uid, b});
  };
  // Round 1, pose noise: a placement within the unmoved tolerance is its previous pose.
  for (const Placement& before : previous.placements) {  // sorted by uid
    const ObjectModel& obj = objectOf(model, before.uid, "keepStayers");
    const Placement* now = res.arrangement.find(before.uid);
    if (model.isStatic(obj) || obj.geometry.empty() || !now || samePose(now->pose, before.pose)) continue;
    if (!withinMotion(before.pose, now->pose, params.unmoved_distance, params.unmoved_yaw)) continue;
    const ObjectProposals* op = proposals.find(before.uid);
    const double h = op ? historyScore(*op, before.pose) : -1.0;
    const double score = h >= 0.0 ? h : now->score;
    res.kept.push_back({before.uid, now->pose, now->score, score, true});
    place(res.arrangement, before.uid, before.pose, score);
    setBox(before.uid, boxOf(obj, before.pose));
  }
  // Round 2, objects the arrangement moved or left out whose old place explains the scan as well.
  for (const Placement& before : previous.placements) {
    const ObjectModel& obj = objectOf(model, before.uid, "keepStayers");
    if (model.isStatic(obj) || obj.geometry.empty()) continue;
    const ObjectProposals* op = proposals.find(before.uid);
    if (!op) continue;
    const Placement* now = res.arrangement.find(before.uid);
    if (now && samePose(now->pose, before.pose)) continue;
    const double h = historyScore(*op, before.pose);
    const double chosen_score = now ? now->score : 0.0;
    const Aabb b = boxOf(obj, before.pose);
    const Aabb* now_box = now ? boxFor(before.uid) : nullptr;  // the chosen pose's, kept in `boxes`
    const bool in_place = now_box && h > params.in_place_min_score &&
                          floorDistance(b.center(), now_box->center()) <= params.in_place_distance;
    const double tolerance = in_place ? std::max(params.tolerance, params.in_place_tolerance) : params.tolerance;
    if (h <= (now ? params.min_score : params.absent_min_score) || h < chosen_score - tolerance) continue;
    std::int32_t occupant = -1;
    for (const auto& ob : boxes)
      if (occupant < 0 && ob.first != before.uid && !atPreviousPose(ob.first) && boxOverlap(b, ob.second) > params.max_overlap)
        occupant = ob.first;
    if (occupant >= 0) {
      log::debug("keepStayers: uid ", before.uid, " does not stay: uid ", occupant, " moved to its previous place");
      continue;
    }
    setBox(before.uid, b);
    res.kept.push_back({before.uid, now ? now->pose : Pose::identity(), chosen_score, h, now != nullptr});
    log::debug("keepStayers: uid ", before.uid, " stays (previous pose ", h, ", chosen ", chosen_score, ")");
    place(res.arrangement, before.uid, before.pose, h);
  }
  std::sort(res.kept.begin(), res.kept.end(), [](const StayDecision& a, const StayDecision& b) { return a.uid < b.uid; });
  return res;
}

}  // namespace rescan::arrange
