// Objects carried on moved furniture; see carry.h.
#include "engine/arrange/carry.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <span>
#include <string>

#include "engine/arrange/placements.h"
#include "engine/core/error.h"
#include "engine/core/log.h"
#include "engine/core/random.h"
#include "engine/points/normals.h"
#include "engine/points/sampling.h"

namespace rescan::arrange {
namespace {

using Clock = std::chrono::steady_clock;

constexpr std::size_t kMaxScorePoints = 65535;  // kernels/propose/score_poses.h limit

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
    if (withinMotion(s_old->pose, s_new->pose, params.moved_distance, params.moved_yaw))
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

}  // namespace rescan::arrange
