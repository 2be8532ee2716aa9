// Objects that stayed; see stay.h.
#include "engine/arrange/stay.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <utility>

#include "engine/arrange/placements.h"
#include "engine/core/error.h"
#include "engine/core/log.h"
#include "engine/points/grid_index.h"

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

// The share of `o`'s model points at `pose` within `distance` of a point of `index` (at most 2000 points looked
// at, evenly strided).
double shareNear(const ObjectModel& o, const Pose& pose, const points::GridIndex& index, double distance) {
  return points::shareNear(index, o.geometry.positions, pose, static_cast<float>(distance));
}

// The share of `o`'s model points at pose `b` within `distance` of its model at pose `a`: 1 when the two
// poses put the object's surface in the same place.
double coincidence(const ObjectModel& o, const Pose& a, const Pose& b, double distance) {
  const PointCloud at_a = transformed(o.geometry, a);
  return shareNear(o, b, points::GridIndex::forNearest(at_a.positions, static_cast<float>(distance)), distance);
}

// Cells of a `cell`-metre grid over the box's floor footprint holding a point of `cloud` inside the box.
std::size_t cellsSeen(const PointCloud& cloud, const Aabb& box, double cell) {
  const auto n = [&](float lo, float hi) { return static_cast<std::size_t>(std::max(1.0, std::ceil((hi - lo) / cell))); };
  const std::size_t nx = n(box.min.x(), box.max.x()), nz = n(box.min.z(), box.max.z());
  if (nx * nz > (std::size_t{1} << 24)) return 0;  // not a footprint of furniture
  std::vector<std::uint8_t> seen(nx * nz, 0);
  for (const Vec3f& p : cloud.positions) {
    if (!box.contains(p)) continue;
    const auto ix = std::min(nx - 1, static_cast<std::size_t>((p.x() - box.min.x()) / cell));
    const auto iz = std::min(nz - 1, static_cast<std::size_t>((p.z() - box.min.z()) / cell));
    seen[ix * nz + iz] = 1;
  }
  return static_cast<std::size_t>(std::count(seen.begin(), seen.end(), std::uint8_t{1}));
}

}  // namespace

StayResult keepStayers(const TemporalModel& model, const Arrangement& previous, const Arrangement& chosen,
                       const ProposalSet& proposals, const StayParams& params, const PointCloud* scan,
                       const PointCloud* previous_scan, const Appearance* appearance) {
  const auto bad = [](const std::string& what) { throw InvalidArgument("keepStayers: " + what); };
  const auto unit = [](double v) { return v >= 0.0 && v <= 1.0; };
  if (!unit(params.min_score)) bad("min_score must be in [0, 1]");
  if (!unit(params.tolerance)) bad("tolerance must be in [0, 1]");
  if (!unit(params.in_place_tolerance) || !unit(params.in_place_min_score)) bad("in_place_tolerance and in_place_min_score must be in [0, 1]");
  if (!(params.in_place_distance >= 0.0)) bad("in_place_distance must be >= 0");
  if (!(params.coincide_distance > 0.0) || !std::isfinite(params.coincide_distance) || !(params.coincide_fraction >= 0.0))
    bad("coincide_distance must be finite and > 0, coincide_fraction >= 0");
  if (!(params.still_distance > 0.0) || !std::isfinite(params.still_distance) || !(params.still_fraction >= 0.0))
    bad("still_distance must be finite and > 0, still_fraction >= 0");
  if (!unit(params.absent_min_score)) bad("absent_min_score must be in [0, 1]");
  if (!unit(params.max_overlap)) bad("max_overlap must be in [0, 1]");
  if (!(params.contact >= 0.0) || !std::isfinite(params.contact)) bad("contact must be >= 0");
  if (!(params.unmoved_distance >= 0.0) || !(params.unmoved_yaw >= 0.0)) bad("unmoved_distance and unmoved_yaw must be >= 0");
  if (!(params.unseen_margin >= 0.0) || !std::isfinite(params.unseen_margin) || !unit(params.unseen_fraction) ||
      !unit(params.partly_seen_fraction) || !unit(params.partly_seen_score) ||
      !(params.unseen_cell >= 0.01) || !std::isfinite(params.unseen_cell))
    bad("unseen_margin must be finite and >= 0, unseen_fraction, partly_seen_fraction and partly_seen_score in [0, 1], "
        "unseen_cell finite and >= 0.01");
  if (!(params.max_colour_off >= 0.0)) bad("max_colour_off must be >= 0");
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
  // Another placed dynamic object that moved into box `b` (overlap above max_overlap), or -1.
  const auto occupantOf = [&](std::int32_t uid, const Aabb& b) {
    for (const auto& ob : boxes)
      if (ob.first != uid && !atPreviousPose(ob.first) && boxOverlap(b, ob.second) > params.max_overlap) return ob.first;
    return std::int32_t{-1};
  };
  // The scan's points, indexed on first use (the still-there test of round 1).
  std::optional<points::GridIndex> scan_index;
  const auto scanIndex = [&]() -> const points::GridIndex* {
    if (!scan || scan->empty()) return nullptr;
    if (!scan_index) scan_index.emplace(points::GridIndex::forNearest(scan->positions, static_cast<float>(params.still_distance)));
    return &*scan_index;
  };
  // Round 1, pose noise: a placement within the unmoved tolerance, or one putting the object's surface where
  // the previous pose put it, is its previous pose.
  for (const Placement& before : previous.placements) {  // sorted by uid
    const ObjectModel& obj = objectOf(model, before.uid, "keepStayers");
    const Placement* now = res.arrangement.find(before.uid);
    if (model.isStatic(obj) || obj.geometry.empty() || !now || samePose(now->pose, before.pose)) continue;
    const bool turned = !withinMotion(before.pose, now->pose, params.unmoved_distance, params.unmoved_yaw);
    if (turned) {
      // Turned in place onto itself (a round lamp by any angle, a square table by 90 degrees): the scan cannot
      // tell the two poses apart, so nothing moved.
      const Aabb* now_box = boxFor(before.uid);
      const Aabb was_box = boxOf(obj, before.pose);
      if (!now_box || floorDistance(was_box.center(), now_box->center()) > params.in_place_distance) continue;
      if (params.coincide_fraction <= 1.0 && coincidence(obj, before.pose, now->pose, params.coincide_distance) >= params.coincide_fraction) {
        log::debug("keepStayers: uid ", before.uid, " turned onto itself: stays");
      } else if (const points::GridIndex* index = scanIndex();
                 params.still_fraction <= 1.0 && index &&
                 shareNear(obj, before.pose, *index, params.still_distance) >=
                     params.still_fraction * shareNear(obj, now->pose, *index, params.still_distance)) {
        log::debug("keepStayers: uid ", before.uid, " turned in place, its surface about where it was: stays");
      } else {
        continue;
      }
    }
    const ObjectProposals* op = proposals.find(before.uid);
    const double h = op ? historyScore(*op, before.pose) : -1.0;
    // Turned in place: the scan cannot tell the two poses apart, so the previous one explains it as well as
    // the chosen one does (a poorer score of its own would only send the rescue pass after it).
    const double score = turned ? std::max(h, now->score) : h >= 0.0 ? h : now->score;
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
    if (h <= (now ? params.min_score : params.absent_min_score) || h < chosen_score - tolerance) {
      log::debug("keepStayers: uid ", before.uid, " does not stay (previous pose ", h, ", chosen ", chosen_score,
                 in_place ? ", in place)" : ")");
      continue;
    }
    const std::int32_t occupant = occupantOf(before.uid, b);
    if (occupant >= 0) {
      log::debug("keepStayers: uid ", before.uid, " does not stay: uid ", occupant, " moved to its previous place");
      continue;
    }
    setBox(before.uid, b);
    res.kept.push_back({before.uid, now ? now->pose : Pose::identity(), chosen_score, h, now != nullptr});
    log::debug("keepStayers: uid ", before.uid, " stays (previous pose ", h, ", chosen ", chosen_score, ")");
    place(res.arrangement, before.uid, before.pose, h);
  }
  // Settled at its previous pose: given there (step 0), or placed there by the arrangement before the previous
  // one too. A place the previous step has just moved it to is a fresh decision that a partial view must not
  // freeze.
  const Arrangement* before_previous = nullptr;
  for (const Arrangement& a : model.arrangements)
    if (a.step < previous.step && (!before_previous || a.step > before_previous->step)) before_previous = &a;
  const auto settled = [&](const Placement& before) {
    if (previous.step == 0) return true;
    const Placement* earlier = before_previous ? before_previous->find(before.uid) : nullptr;
    return earlier && withinMotion(earlier->pose, before.pose, params.unmoved_distance, params.unmoved_yaw);
  };
  // Round 3, objects still left out, or kept at their previous pose on a poorer score, whose previous place
  // the scan did not see: their previous score stands (no later pass takes them elsewhere for want of points).
  if (params.keep_unseen && scan && previous_scan)
    for (const Placement& before : previous.placements) {
      const ObjectModel& obj = objectOf(model, before.uid, "keepStayers");
      if (model.isStatic(obj) || obj.geometry.empty()) continue;
      const Placement* now_pl = res.arrangement.find(before.uid);
      // Moved by the arrangement: considered only when its chosen place shows another colour.
      const bool moved = now_pl && !samePose(now_pl->pose, before.pose);
      std::optional<double> colour_off;
      if (moved) {
        if (appearance && params.max_colour_off < 3.0) colour_off = appearance->off(obj, now_pl->pose);
        if (!colour_off || *colour_off <= params.max_colour_off) continue;
      } else if (now_pl && now_pl->score >= before.score) {
        continue;
      }
      // Its column: what stood there, and what it stood on and hid, down to the floor (the model of an
      // object holds only what scans saw of it: a chair's seat and back, not its legs).
      Aabb grown = posedBox(obj, before.pose, -params.unseen_margin);
      grown.min.y() = std::numeric_limits<float>::lowest();
      const std::size_t now = cellsSeen(*scan, grown, params.unseen_cell), was = cellsSeen(*previous_scan, grown, params.unseen_cell);
      if (static_cast<double>(now) > params.unseen_fraction * static_cast<double>(was)) {
        if (moved) continue;
        // Partly seen: what the scan shows of its place, the previous pose explains.
        const double seen = static_cast<double>(now) / static_cast<double>(was);  // was > 0 here
        const ObjectProposals* op = proposals.find(before.uid);
        const double score = now_pl ? now_pl->score : op ? historyScore(*op, before.pose) : -1.0;
        if (seen > params.partly_seen_fraction || score < params.partly_seen_score * seen || !settled(before)) continue;
      }
      const Aabb b = boxOf(obj, before.pose);
      if (const std::int32_t occupant = occupantOf(before.uid, b); (!now_pl || moved) && occupant >= 0) {
        log::debug("keepStayers: uid ", before.uid, " unseen, but uid ", occupant, " moved to its previous place");
        continue;
      }
      setBox(before.uid, b);
      res.kept.push_back({.uid = before.uid, .chosen = now_pl ? now_pl->pose : Pose::identity(), .chosen_score = now_pl ? now_pl->score : 0.0,
                          .history_score = before.score, .was_placed = now_pl != nullptr, .unseen = true, .cells_now = now,
                          .cells_before = was});
      log::debug("keepStayers: uid ", before.uid, " unseen (", now, " footprint cells seen, ", was, " before)",
                 moved ? ", its chosen place shows another colour (" + std::to_string(*colour_off) + " off)" : std::string(), ": stays");
      place(res.arrangement, before.uid, before.pose, before.score);
    }
  std::sort(res.kept.begin(), res.kept.end(), [](const StayDecision& a, const StayDecision& b) { return a.uid < b.uid; });
  return res;
}

}  // namespace rescan::arrange
