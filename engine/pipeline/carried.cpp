// Objects carried on moved furniture; see carried.h.
#include "engine/pipeline/carried.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <set>
#include <string>

#include "engine/core/assignment.h"
#include "engine/core/error.h"
#include "engine/core/log.h"
#include "engine/core/random.h"
#include "engine/points/normals.h"
#include "engine/points/sampling.h"

namespace rescan::pipeline {
namespace {

using Clock = std::chrono::steady_clock;

constexpr std::size_t kMaxScorePoints = 65535;  // kernels/score_poses.h limit

void checkSupport(const SupportParams& p) {
  if (!(p.contact >= 0.0) || !std::isfinite(p.contact)) throw InvalidArgument("inferSupports: contact must be >= 0");
  if (!(p.footprint_margin >= 0.0) || !std::isfinite(p.footprint_margin))
    throw InvalidArgument("inferSupports: footprint_margin must be >= 0");
  if (!std::isfinite(p.min_height)) throw InvalidArgument("inferSupports: min_height must be finite");
}

void checkCarry(const CarryParams& p) {
  checkSupport(p.support);
  const auto bad = [](const std::string& what) { throw InvalidArgument("carryOnSupports: " + what); };
  if (!(p.moved_distance >= 0.0) || !(p.moved_yaw >= 0.0)) bad("moved_distance and moved_yaw must be >= 0");
  if (!(p.min_score >= 0.0 && p.min_score <= 1.0)) bad("min_score must be in [0, 1]");
  if (!(p.min_gain >= 0.0 && p.min_gain <= 1.0)) bad("min_gain must be in [0, 1]");
  if (!(p.skip_bottom >= 0.0) || !std::isfinite(p.skip_bottom)) bad("skip_bottom must be >= 0");
  if (!(p.proposal_radius >= 0.0) || !std::isfinite(p.proposal_radius)) bad("proposal_radius must be >= 0");
  if (!(p.duplicate_distance >= 0.0) || !std::isfinite(p.duplicate_distance)) bad("duplicate_distance must be >= 0");
}

double yawDelta(const Pose& a, const Pose& b) {
  double d = b.yaw() - a.yaw();
  while (d > std::numbers::pi) d -= 2 * std::numbers::pi;
  while (d <= -std::numbers::pi) d += 2 * std::numbers::pi;
  return d;
}

const ObjectModel& objectOf(const TemporalModel& model, std::int32_t uid, const char* fn) {
  const ObjectModel* o = model.find(uid);
  if (!o) throw InvalidArgument(std::string(fn) + ": the arrangement places uid " + std::to_string(uid) +
                                " which the model lacks");
  return *o;
}

// Does the child's footprint centre (object frame of the support) lie in the support's x-z box?
bool onFootprint(const Aabb& support_box, const Vec3d& q, double margin) {
  return q.x() >= support_box.min.x() - margin && q.x() <= support_box.max.x() + margin &&
         q.z() >= support_box.min.z() - margin && q.z() <= support_box.max.z() + margin;
}

// The child's footprint centre (x-z box centre) and bottom of its posed geometry, scan frame.
Vec3d footOf(const PointCloud& geometry, const Pose& pose, double& half_extent) {
  const Aabb b = bounds(transformed(geometry, pose));
  const Vec3f c = b.center();
  const Vec3f s = b.size();
  half_extent = 0.5 * std::max(s.x(), s.z());
  return {c.x(), b.min.y(), c.z()};
}

// The finest Poisson level at or above `want` within the kernels' point limit.
const PointCloud& levelAtMost(const points::PointLevels& lv, int want) {
  for (int i = want; i < 4; ++i)
    if (lv.level[i].size() <= kMaxScorePoints) return lv.level[i];
  return lv.level[3];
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

double boxVolume(const Aabb& b) {
  const Vec3f s = (b.max - b.min).cwiseMax(Vec3f::Zero());
  return static_cast<double>(s.x()) * s.y() * s.z();
}

// The volume two boxes share, as a fraction of the smaller one's.
double boxOverlap(const Aabb& a, const Aabb& b) {
  const double v = boxVolume({a.min.cwiseMax(b.min), a.max.cwiseMin(b.max)});
  const double m = std::min(boxVolume(a), boxVolume(b));
  return m > 0.0 ? v / m : (v > 0.0 ? 1.0 : 0.0);
}

}  // namespace

std::vector<SupportRelation> inferSupports(const TemporalModel& model, const Arrangement& arrangement,
                                           const SupportParams& params) {
  checkSupport(params);
  struct Item {
    std::int32_t uid;
    const ObjectModel* obj;
    Pose pose;
    Aabb box;          // object frame
    Vec3d foot;        // posed footprint centre (x, bottom, z)
    double half = 0.0; // posed x-z half extent
  };
  std::vector<Item> items;
  for (const Placement& pl : arrangement.placements) {
    const ObjectModel& o = objectOf(model, pl.uid, "inferSupports");
    if (model.isStatic(o) || o.geometry.empty()) continue;
    Item it{pl.uid, &o, pl.pose, bounds(o.geometry), Vec3d::Zero(), 0.0};
    it.foot = footOf(o.geometry, pl.pose, it.half);
    items.push_back(it);
  }
  std::vector<SupportRelation> out;
  for (const Item& c : items) {
    const double r = std::max(0.05, c.half);
    bool found = false;
    SupportRelation best;
    for (const Item& s : items) {
      if (s.uid == c.uid) continue;
      // The support must be larger on the floor than what it carries.
      const Vec3f ss = s.box.size();
      if (0.5 * std::max(ss.x(), ss.z()) <= c.half) continue;
      const Pose inv = s.pose.inverse();
      const Vec3d q = inv.R * c.foot + inv.t;  // footprint centre in the support's frame
      if (!onFootprint(s.box, q, params.footprint_margin)) continue;
      // Surface under the child: the highest support point within the child's footprint and not above its
      // bottom (plus the contact tolerance).
      double surface = -std::numeric_limits<double>::infinity();
      for (const Vec3f& p : s.obj->geometry.positions) {
        if (std::abs(p.x() - q.x()) > r || std::abs(p.z() - q.z()) > r) continue;
        if (p.y() > q.y() + params.contact) continue;
        surface = std::max(surface, static_cast<double>(p.y()));
      }
      if (!std::isfinite(surface)) continue;
      if (q.y() - surface > params.contact) continue;
      if (surface - s.box.min.y() < params.min_height) continue;
      const double surface_scan = surface + (c.foot.y() - q.y());
      if (!found || surface_scan > best.surface + 1e-9 || (std::abs(surface_scan - best.surface) <= 1e-9 && s.uid < best.support)) {
        best = {c.uid, s.uid, c.foot.y(), surface_scan};
        found = true;
      }
    }
    if (found) out.push_back(best);
  }
  std::sort(out.begin(), out.end(), [](const SupportRelation& a, const SupportRelation& b) {
    return a.bottom != b.bottom ? a.bottom < b.bottom : a.child < b.child;
  });
  return out;
}

CarryResult carryOnSupports(const TemporalModel& model, const Arrangement& previous, const Arrangement& chosen,
                            const kernels::DeviceField& field, const ProposalSet* proposals,
                            const CarryParams& params) {
  const auto t0 = Clock::now();
  checkCarry(params);
  CarryResult res;
  res.arrangement = chosen;
  if (!params.enabled) return res;
  res.relations = inferSupports(model, previous, params.support);
  for (const SupportRelation& rel : res.relations) log::debug("carryOnSupports: uid ", rel.child, " rests on ", rel.support);

  for (const SupportRelation& rel : res.relations) {
    const Placement* s_old = previous.find(rel.support);
    const Placement* c_old = previous.find(rel.child);
    const Placement* s_new = res.arrangement.find(rel.support);
    if (!s_old || !c_old || !s_new) continue;  // the support is gone: the arrangement decides about the child
    if (s_old->pose.floorDistanceTo(s_new->pose) <= params.moved_distance &&
        std::abs(yawDelta(s_old->pose, s_new->pose)) <= params.moved_yaw)
      continue;
    const ObjectModel& child = objectOf(model, rel.child, "carryOnSupports");
    const ObjectModel& support = objectOf(model, rel.support, "carryOnSupports");
    const Pose motion = s_new->pose * s_old->pose.inverse();
    const Pose carried = motion * c_old->pose;

    PointCloud geom;
    geom.positions = child.geometry.positions;
    geom.normals = child.geometry.normals;
    if (!geom.hasNormals()) points::estimateNormals(geom);
    const points::PointLevels lv =
        points::buildLevels(geom, hashIndex(params.seed, static_cast<std::uint64_t>(child.uid)));
    const PointCloud& l2 = levelAtMost(lv, 1);
    const PointCloud& l1 = levelAtMost(lv, 0);

    // Poses tried: the carried one, the carried one refined, the child's proposals that rest on the
    // support's new footprint near the carried pose.
    std::vector<Pose> tries{carried};
    const kernels::IcpRefineResult rr = kernels::refinePoses(field, l2, std::span<const Pose>(&carried, 1), params.icp);
    tries.push_back(rr.poses.front());
    if (proposals) {
      if (const ObjectProposals* op = proposals->find(child.uid)) {
        const Aabb sbox = bounds(support.geometry);
        const Pose sinv = s_new->pose.inverse();
        for (const PoseCandidate& pc : op->candidates) {
          if (pc.from_history || pc.pose.floorDistanceTo(carried) > params.proposal_radius) continue;
          double half = 0.0;
          const Vec3d foot = footOf(child.geometry, pc.pose, half);
          const Vec3d q = sinv.R * foot + sinv.t;
          if (onFootprint(sbox, q, params.support.footprint_margin)) tries.push_back(pc.pose);
        }
      }
    }
    const Placement* c_new = res.arrangement.find(rel.child);
    if (c_new) tries.push_back(c_new->pose);
    // The decision cloud: the child above its base.
    PointCloud raised;
    {
      const float base = bounds(l1).min.y() + static_cast<float>(params.skip_bottom);
      std::vector<std::uint32_t> keep;
      for (std::size_t i = 0; i < l1.size(); ++i)
        if (l1.positions[i].y() > base) keep.push_back(static_cast<std::uint32_t>(i));
      raised = keep.size() >= 10 && keep.size() * 5 >= l1.size() ? subset(l1, keep) : l1;
    }
    const std::vector<double> scores = kernels::scorePoses(field, raised, tries, params.score);

    CarryDecision d;
    d.child = rel.child;
    d.support = rel.support;
    d.was_placed = c_new != nullptr;
    d.chosen_score = c_new ? scores.back() : 0.0;
    const std::size_t n_try = c_new ? tries.size() - 1 : tries.size();
    std::size_t best = 0;
    for (std::size_t i = 1; i < n_try; ++i)
      if (scores[i] > scores[best]) best = i;
    d.carried = tries[best];
    d.carried_score = scores[best];
    bool duplicate = false;
    for (const Placement& p : res.arrangement.placements) {
      if (p.uid == child.uid) continue;
      const ObjectModel& o = objectOf(model, p.uid, "carryOnSupports");
      duplicate = duplicate || (o.class_id == child.class_id && p.pose.floorDistanceTo(d.carried) < params.duplicate_distance);
    }
    d.applied = !duplicate && d.carried_score > params.min_score && d.carried_score >= d.chosen_score + params.min_gain;
    if (d.applied) {
      ++res.applied;
      const double full = kernels::scorePoses(field, l1, std::span<const Pose>(&d.carried, 1), params.score).front();
      place(res.arrangement, child.uid, d.carried, full);
    }
    log::debug("carryOnSupports: uid ", d.child, " on ", d.support, ": carried score ", d.carried_score,
               " chosen ", d.chosen_score, d.applied ? " (applied)" : "");
    res.decisions.push_back(d);
  }
  res.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return res;
}

RescueResult rescuePoorPlacements(const TemporalModel& model, const Arrangement& previous, const Arrangement& chosen,
                                  const ProposalSet& proposals, const RescueParams& params) {
  const auto bad = [](const std::string& what) { throw InvalidArgument("rescuePoorPlacements: " + what); };
  if (!(params.poor_score >= 0.0 && params.poor_score <= 1.0)) bad("poor_score must be in [0, 1]");
  if (!(params.min_score >= 0.0 && params.min_score <= 1.0)) bad("min_score must be in [0, 1]");
  if (!(params.min_gain >= 0.0 && params.min_gain <= 1.0)) bad("min_gain must be in [0, 1]");
  if (!(params.max_overlap >= 0.0 && params.max_overlap <= 1.0)) bad("max_overlap must be in [0, 1]");
  if (!(params.contact >= 0.0) || !std::isfinite(params.contact)) bad("contact must be >= 0");
  RescueResult res;
  res.arrangement = chosen;
  if (!params.enabled) return res;

  const auto boxOf = [&](const ObjectModel& o, const Pose& pose) { return posedBox(o, pose, params.contact); };
  // Boxes of the placed dynamic objects, by uid (kept up to date as placements change).
  std::vector<std::pair<std::int32_t, Aabb>> boxes;
  for (const Placement& p : res.arrangement.placements) {
    const ObjectModel& o = objectOf(model, p.uid, "rescuePoorPlacements");
    if (!model.isStatic(o) && !o.geometry.empty()) boxes.push_back({p.uid, boxOf(o, p.pose)});
  }
  std::vector<std::int32_t> uids;
  for (const Placement& p : previous.placements) uids.push_back(p.uid);
  std::sort(uids.begin(), uids.end());
  for (const std::int32_t uid : uids) {
    const ObjectModel& obj = objectOf(model, uid, "rescuePoorPlacements");
    if (model.isStatic(obj) || obj.geometry.empty()) continue;
    const ObjectProposals* op = proposals.find(uid);
    if (!op) continue;
    const Placement* now = res.arrangement.find(uid);
    const double chosen_score = now ? now->score : 0.0;
    if (now && chosen_score >= params.poor_score) continue;
    for (const PoseCandidate& pc : op->candidates) {  // best first
      if (pc.score <= params.min_score || pc.score < chosen_score + params.min_gain) break;
      if (pc.from_history) continue;
      const Aabb b = boxOf(obj, pc.pose);
      bool occupied = false;
      for (const auto& ob : boxes) occupied = occupied || (ob.first != uid && boxOverlap(b, ob.second) > params.max_overlap);
      if (occupied) continue;
      bool boxed = false;
      for (auto& ob : boxes)
        if (ob.first == uid) {
          ob.second = b;
          boxed = true;
        }
      if (!boxed) boxes.push_back({uid, b});
      res.rescued.push_back({uid, pc.pose, pc.score, chosen_score, now != nullptr});
      log::debug("rescuePoorPlacements: uid ", uid, " from score ", chosen_score, " to ", pc.score);
      place(res.arrangement, uid, pc.pose, pc.score);
      break;
    }
  }
  return res;
}

namespace {

double motionOf(const Placement* before, const Pose& to, const LookalikeParams& p) {
  if (!p.least_motion) return 0.0;
  if (!before) return p.unseen_motion;
  const double unseen = before->score < p.slot_score ? p.unseen_motion : 0.0;
  return unseen + before->pose.floorDistanceTo(to) + p.yaw_weight * std::abs(yawDelta(before->pose, to));
}

void checkLookalike(const LookalikeParams& p) {
  const auto bad = [](const std::string& what) { throw InvalidArgument("assignLookalikes: " + what); };
  const auto unit = [](double x) { return x >= 0.0 && x <= 1.0; };
  if (!unit(p.slot_score) || !unit(p.proposal_score) || !unit(p.score_tolerance) || !unit(p.max_overlap))
    bad("slot_score, proposal_score, score_tolerance and max_overlap must be in [0, 1]");
  for (const double m : {p.match_radius, p.yaw_weight, p.unseen_motion, p.contact})
    if (!(m >= 0.0) || !std::isfinite(m)) bad("match_radius, yaw_weight, unseen_motion and contact must be finite and >= 0");
}

}  // namespace

LookalikeResult assignLookalikes(const TemporalModel& model, const Arrangement& previous, const Arrangement& chosen,
                                 const ProposalSet& proposals, const LookalikeParams& params) {
  checkLookalike(params);
  LookalikeResult res;
  res.arrangement = chosen;
  if (!params.enabled) return res;

  // Members by class: the dynamic objects with geometry and proposals that either arrangement places.
  std::map<std::int32_t, std::vector<std::int32_t>> groups;
  std::set<std::int32_t> seen;
  for (const Arrangement* a : {&previous, &chosen})
    for (const Placement& p : a->placements) {
      const ObjectModel& o = objectOf(model, p.uid, "assignLookalikes");
      if (model.isStatic(o) || o.geometry.empty() || !proposals.find(o.uid)) continue;
      if (seen.insert(o.uid).second) groups[o.class_id].push_back(o.uid);
    }

  constexpr double kFill = 1e4;        // per filled slot: fill as many as possible first
  constexpr double kInfeasible = 1e8;  // a member that cannot fill that slot
  constexpr double kSwitch = 1e-6;     // ties keep the arrangement's choice
  for (auto& [cls, members] : groups) {
    std::sort(members.begin(), members.end());
    const auto isMember = [&](std::int32_t uid) { return std::binary_search(members.begin(), members.end(), uid); };
    struct Slot {
      Pose pose;
      double score = 0.0;
      std::int32_t occupant = 0;  // 0: an unoccupied proposal
    };
    std::vector<Slot> slots;
    for (const std::int32_t uid : members)
      if (const Placement* c = res.arrangement.find(uid); c && c->score >= params.slot_score) slots.push_back({c->pose, c->score, uid});
    // What is occupied: every placed dynamic object but the members' poorly explained placements.
    std::vector<Aabb> occupied;
    for (const Placement& p : res.arrangement.placements) {
      const ObjectModel& o = objectOf(model, p.uid, "assignLookalikes");
      if (model.isStatic(o) || o.geometry.empty() || (isMember(p.uid) && p.score < params.slot_score)) continue;
      occupied.push_back(posedBox(o, p.pose, params.contact));
    }
    for (const std::int32_t uid : members) {
      const ObjectModel& o = objectOf(model, uid, "assignLookalikes");
      for (const PoseCandidate& pc : proposals.find(uid)->candidates) {  // best first
        if (pc.score < params.proposal_score) break;
        const bool known = std::any_of(slots.begin(), slots.end(), [&](const Slot& s) {
          return s.pose.floorDistanceTo(pc.pose) < params.match_radius;
        });
        if (known) continue;
        const Aabb b = posedBox(o, pc.pose, params.contact);
        if (std::any_of(occupied.begin(), occupied.end(), [&](const Aabb& ob) { return boxOverlap(b, ob) > params.max_overlap; }))
          continue;
        slots.push_back({pc.pose, pc.score, 0});
      }
    }
    if (slots.empty()) continue;

    // How member m fills slot s: its own placement there, or its best proposal near it that scores as well.
    const std::size_t nm = members.size(), ns = slots.size(), n = nm + ns;
    struct Fill {
      bool ok = false;
      Pose pose;
      double score = 0.0;
    };
    const auto indexOf = [&](std::int32_t uid) {
      return static_cast<std::size_t>(std::lower_bound(members.begin(), members.end(), uid) - members.begin());
    };
    std::vector<Fill> fill(nm * ns);
    for (std::size_t m = 0; m < nm; ++m)
      for (std::size_t s = 0; s < ns; ++s) {
        Fill& f = fill[m * ns + s];
        if (slots[s].occupant == members[m]) {
          f = {true, slots[s].pose, slots[s].score};
          continue;
        }
        for (const PoseCandidate& pc : proposals.find(members[m])->candidates)
          if (pc.pose.floorDistanceTo(slots[s].pose) < params.match_radius &&
              pc.score >= slots[s].score - params.score_tolerance && (!f.ok || pc.score > f.score))
            f = {true, pc.pose, pc.score};
      }
    // Rows: members, then one dummy per slot (a slot left empty); columns: slots, then one dummy per member
    // (a member left without a slot).
    std::vector<double> cost(n * n, 0.0);
    for (std::size_t m = 0; m < nm; ++m)
      for (std::size_t s = 0; s < ns; ++s) {
        const Fill& f = fill[m * ns + s];
        cost[m * n + s] = f.ok ? motionOf(previous.find(members[m]), f.pose, params) - kFill +
                                     (slots[s].occupant == members[m] ? 0.0 : kSwitch)
                               : kInfeasible;
      }
    const std::vector<std::size_t> col_of = minCostAssignment(cost, n);

    bool changes = false;
    for (std::size_t m = 0; m < nm; ++m) {
      const bool has_slot = col_of[m] < ns && fill[m * ns + col_of[m]].ok;
      if (has_slot ? slots[col_of[m]].occupant != members[m] : [&] {
            const Placement* c = res.arrangement.find(members[m]);
            return c && c->score >= params.slot_score;  // its slot went to another member
          }())
        changes = true;
    }
    if (!changes) continue;

    // Apply: members with a slot take it; a member without one keeps a placement that no slot took.
    std::vector<Aabb> taken;
    std::vector<std::pair<std::size_t, std::size_t>> assigned;  // (member, slot)
    for (std::size_t m = 0; m < nm; ++m)
      if (col_of[m] < ns && fill[m * ns + col_of[m]].ok) {
        assigned.push_back({m, col_of[m]});
        taken.push_back(posedBox(objectOf(model, members[m], "assignLookalikes"), fill[m * ns + col_of[m]].pose, params.contact));
      }
    // A member without a slot loses its placement when that explained scan points (its slot went to
    // another member) or overlaps a slot taken; otherwise it keeps it (a poorly explained one).
    std::vector<std::int32_t> lost;
    for (const Placement& p : res.arrangement.placements) {
      if (!isMember(p.uid)) continue;
      const std::size_t m = indexOf(p.uid);
      if (std::any_of(assigned.begin(), assigned.end(), [&](const auto& a) { return a.first == m; })) continue;
      const Aabb b = posedBox(objectOf(model, p.uid, "assignLookalikes"), p.pose, params.contact);
      if (p.score < params.slot_score &&
          std::none_of(taken.begin(), taken.end(), [&](const Aabb& t) { return boxOverlap(b, t) > params.max_overlap; }))
        continue;
      lost.push_back(p.uid);
      res.changed.push_back({p.uid, true, false, p.pose, 0.0, 0});
      log::debug("assignLookalikes: uid ", p.uid, " left out (its place went to a lookalike)");
    }
    std::erase_if(res.arrangement.placements, [&](const Placement& p) {
      return std::find(lost.begin(), lost.end(), p.uid) != lost.end();
    });
    for (const auto& [m, s] : assigned) {
      const Fill& f = fill[m * ns + s];
      const std::int32_t uid = members[m];
      if (slots[s].occupant == uid) continue;  // where it was
      res.changed.push_back({uid, chosen.find(uid) != nullptr, true, f.pose, f.score, slots[s].occupant});
      log::debug("assignLookalikes: uid ", uid, " takes the place of ", slots[s].occupant ? std::to_string(slots[s].occupant) : std::string("a proposal"),
                 " (score ", f.score, ", the slot's ", slots[s].score, ")");
      place(res.arrangement, uid, f.pose, f.score);
    }
    std::sort(res.arrangement.placements.begin(), res.arrangement.placements.end(),
              [](const Placement& x, const Placement& y) { return x.uid < y.uid; });
  }
  std::sort(res.changed.begin(), res.changed.end(), [](const LookalikeDecision& a, const LookalikeDecision& b) { return a.uid < b.uid; });
  return res;
}

}  // namespace rescan::pipeline
