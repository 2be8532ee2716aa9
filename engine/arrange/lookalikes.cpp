// Lookalikes matched by least motion; see lookalikes.h.
#include "engine/arrange/lookalikes.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "engine/arrange/placements.h"
#include "engine/core/assignment.h"
#include "engine/core/error.h"
#include "engine/core/log.h"

namespace rescan::arrange {
namespace {

// Motion charged to a member the previous arrangement places (`before`), moving to `to`.
double motionOf(const Placement& before, const Pose& to, const LookalikeParams& p) {
  if (!p.least_motion) return 0.0;
  const double unseen = before.score < p.slot_score ? p.unseen_motion : 0.0;
  return unseen + before.pose.floorDistanceTo(to) + p.yaw_weight * std::abs(yawDelta(before.pose, to));
}

void checkLookalike(const LookalikeParams& p) {
  const auto bad = [](const std::string& what) { throw InvalidArgument("assignLookalikes: " + what); };
  const auto unit = [](double x) { return x >= 0.0 && x <= 1.0; };
  if (!unit(p.slot_score) || !unit(p.proposal_score) || !unit(p.score_tolerance) || !unit(p.max_overlap) ||
      !unit(p.pin_score))
    bad("slot_score, proposal_score, score_tolerance, max_overlap and pin_score must be in [0, 1]");
  for (const double m : {p.match_radius, p.yaw_weight, p.unseen_motion, p.contact, p.colour_weight, p.colour_noise,
                         p.unmoved_distance, p.unmoved_yaw, p.swap_colour_gain})
    if (!(m >= 0.0) || !std::isfinite(m))
      bad("match_radius, yaw_weight, unseen_motion, contact, colour_weight, colour_noise, unmoved_distance, unmoved_yaw "
          "and swap_colour_gain must be finite and >= 0");
}

// A member at its previous pose (its placement there explains scan points) and how far the colour the scan
// shows there is from its own (none without colour evidence).
struct Home {
  std::int32_t uid = 0;
  Pose pose;
  std::optional<double> off;
};

// Two homes the colours swap (LookalikeParams::swap_colour_gain): each member's best proposal at the
// other's home scoring at least slot_score, and its colour difference there.
struct ColourSwap {
  double gain = 0.0;
  std::size_t a = 0, b = 0;  // indices into the homes
  PoseCandidate a_at_b, b_at_a;
  double a_off = 0.0, b_off = 0.0;
};

// The pairs of `homes` (those `allowed`) that the colours swap, the strongest evidence first (ties in home
// order), each home in one pair at most. `colourOff(uid, pose)`: the colour evidence of a pose.
template <class ColourOff, class Allowed>
std::vector<ColourSwap> colourSwaps(const std::vector<Home>& homes, const ProposalSet& proposals, const LookalikeParams& params,
                                    const ColourOff& colourOff, const Allowed& allowed) {
  std::vector<ColourSwap> chosen;
  if (!(params.swap_colour_gain > 0.0 && params.swap_colour_gain <= 1.0)) return chosen;
  // Home h's uid's best proposal at `at` scoring at least slot_score, and its colour difference there.
  const auto bestAt = [&](const Home& h, const Pose& at) -> std::optional<std::pair<PoseCandidate, double>> {
    const PoseCandidate* best = nullptr;
    for (const PoseCandidate& pc : proposals.find(h.uid)->candidates)
      if (pc.score >= params.slot_score && pc.pose.floorDistanceTo(at) < params.match_radius && (!best || pc.score > best->score))
        best = &pc;
    if (!best) return std::nullopt;
    const std::optional<double> d = colourOff(h.uid, best->pose);
    if (!d) return std::nullopt;
    return std::make_pair(*best, *d);
  };
  std::vector<ColourSwap> found;
  for (std::size_t a = 0; a < homes.size(); ++a) {
    if (!homes[a].off) continue;
    for (std::size_t b = a + 1; b < homes.size(); ++b) {
      if (!homes[b].off || !allowed(homes[a].uid, homes[b].uid)) continue;
      const auto a_there = bestAt(homes[a], homes[b].pose), b_there = bestAt(homes[b], homes[a].pose);
      if (!a_there || !b_there) continue;
      const double gain_at_b = *homes[b].off - a_there->second, gain_at_a = *homes[a].off - b_there->second;
      const double against = -0.25 * params.swap_colour_gain;  // what one place may say against it
      if (gain_at_b > against && gain_at_a > against && gain_at_a + gain_at_b >= params.swap_colour_gain)
        found.push_back({gain_at_a + gain_at_b, a, b, a_there->first, b_there->first, a_there->second, b_there->second});
    }
  }
  std::stable_sort(found.begin(), found.end(), [](const ColourSwap& x, const ColourSwap& y) { return x.gain > y.gain; });
  std::vector<bool> swapped(homes.size(), false);
  for (const ColourSwap& w : found) {
    if (swapped[w.a] || swapped[w.b]) continue;
    swapped[w.a] = swapped[w.b] = true;
    chosen.push_back(w);
  }
  return chosen;
}

}  // namespace

LookalikeResult assignLookalikes(const TemporalModel& model, const Arrangement& previous, const Arrangement& chosen,
                                 const ProposalSet& proposals, const LookalikeParams& params, const Appearance* appearance) {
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

  // A member's placement is a slot when it explains scan points: it scores at least slot_score, or it is
  // at the member's previous pose scoring at least pin_score (a place seen only in part still holds it).
  const auto holdsPlace = [&](const Placement& c) {
    if (c.score >= params.slot_score) return true;
    if (!params.pin_unmoved || c.score < params.pin_score) return false;
    const Placement* before = previous.find(c.uid);
    return before && withinMotion(before->pose, c.pose, params.unmoved_distance, params.unmoved_yaw);
  };
  // Colour evidence for a fill: how far the colour the scan shows where `uid` would stand at `pose` is
  // from its previous colour (nothing without colours). Asked again for the same poses (a home in the swaps
  // across classes and in its class, a fill's test and its cost), so each answer is kept.
  std::map<std::int32_t, std::vector<std::pair<Pose, std::optional<double>>>> colour_seen;
  const auto colourOff = [&](std::int32_t uid, const Pose& pose) -> std::optional<double> {
    if (!appearance || params.colour_weight <= 0.0) return std::nullopt;
    auto& seen_poses = colour_seen[uid];
    for (const auto& [at, off] : seen_poses)
      if (at.R == pose.R && at.t == pose.t) return off;
    const std::optional<double> off = appearance->off(objectOf(model, uid, "assignLookalikes"), pose);
    seen_poses.emplace_back(pose, off);
    return off;
  };
  // Swaps across classes: two members of different classes, each at its previous pose, that the colours
  // swap as they swap two lookalikes of one class below. The class of an object the first scan did not
  // show is a guess from its extents (docs/transfer.md, "New objects"), so a bag seen first at step 1 can
  // be a "box"; and the swap needs both shapes to fit both places and both places to show the other's
  // colour, which two unrelated objects do not.
  std::set<std::int32_t> swapped_across;  // pinned to the place the swap gave them, as a pair swapped below
  {
    std::vector<Home> homes;
    for (const auto& [cls, members] : groups)
      for (const std::int32_t uid : members) {
        const Placement* c = res.arrangement.find(uid);
        const Placement* before = previous.find(uid);
        if (c && before && holdsPlace(*c) && withinMotion(before->pose, c->pose, params.unmoved_distance, params.unmoved_yaw))
          homes.push_back({uid, c->pose, colourOff(uid, c->pose)});
      }
    std::sort(homes.begin(), homes.end(), [](const Home& x, const Home& y) { return x.uid < y.uid; });
    const auto otherClass = [&](std::int32_t a, std::int32_t b) {
      return objectOf(model, a, "assignLookalikes").class_id != objectOf(model, b, "assignLookalikes").class_id;
    };
    for (const ColourSwap& w : colourSwaps(homes, proposals, params, colourOff, otherClass)) {
      const Home &a = homes[w.a], &b = homes[w.b];
      place(res.arrangement, a.uid, w.a_at_b.pose, w.a_at_b.score);
      place(res.arrangement, b.uid, w.b_at_a.pose, w.b_at_a.score);
      swapped_across.insert({a.uid, b.uid});
      res.changed.push_back({a.uid, true, true, w.a_at_b.pose, w.a_at_b.score, b.uid});
      res.changed.push_back({b.uid, true, true, w.b_at_a.pose, w.b_at_a.score, a.uid});
      log::debug("assignLookalikes: uids ", a.uid, " and ", b.uid, " of two classes swapped (colour gain ", w.gain, ")");
    }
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
      if (const Placement* c = res.arrangement.find(uid); c && holdsPlace(*c)) slots.push_back({c->pose, c->score, uid});
    // What is occupied: every placed dynamic object but the members' poorly explained placements.
    std::vector<Aabb> occupied;
    for (const Placement& p : res.arrangement.placements) {
      const ObjectModel& o = objectOf(model, p.uid, "assignLookalikes");
      if (model.isStatic(o) || o.geometry.empty() || (isMember(p.uid) && !holdsPlace(p))) continue;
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
    const auto colourMatches = [&](std::int32_t uid, const Pose& pose) {
      const std::optional<double> d = colourOff(uid, pose);
      return d && *d <= params.colour_noise;
    };
    // A slot whose occupant clearly shows another colour there than it had, beyond twice colour_noise: a
    // lookalike of another paint stands there now. Evidence for a member whose own placement explains scan
    // points, or where the occupant stands at its previous pose (a swap); not for a member left out (or
    // placed where the scan shows nothing) taking the place the passes moved an occupant to, where a small
    // object's colour mixes in its new surroundings.
    std::vector<int> occupant_off(ns, -1), occupant_stayed(ns, -1);
    const auto occupantOff = [&](std::size_t s, bool member_placed) {
      if (occupant_off[s] < 0) {
        const Placement* before = slots[s].occupant ? previous.find(slots[s].occupant) : nullptr;
        occupant_stayed[s] = before && withinMotion(before->pose, slots[s].pose, params.unmoved_distance, params.unmoved_yaw);
        const std::optional<double> d = slots[s].occupant ? colourOff(slots[s].occupant, slots[s].pose) : std::nullopt;
        occupant_off[s] = d && *d > 2.0 * params.colour_noise ? 1 : 0;
      }
      return occupant_off[s] == 1 && (occupant_stayed[s] == 1 || member_placed);
    };
    std::vector<Fill> fill(nm * ns);
    for (std::size_t m = 0; m < nm; ++m) {
      const Placement* here = res.arrangement.find(members[m]);
      const bool placed_now = here && holdsPlace(*here);  // it explains scan points elsewhere
      for (std::size_t s = 0; s < ns; ++s) {
        Fill& f = fill[m * ns + s];
        if (slots[s].occupant == members[m]) {
          f = {true, slots[s].pose, slots[s].score};
          continue;
        }
        for (const PoseCandidate& pc : proposals.find(members[m])->candidates) {
          if (pc.pose.floorDistanceTo(slots[s].pose) >= params.match_radius || (f.ok && pc.score <= f.score)) continue;
          // Within score_tolerance of the slot's score; or, when the colours say the occupant is not the
          // object standing there and this member is, explaining scan points there at all (slot_score):
          // lookalikes of different shape and paint that swapped places fit each other's places by up to
          // 0.25 less than the occupant's model does, whose model a partial view completed differently.
          if (pc.score >= slots[s].score - params.score_tolerance ||
              (pc.score >= params.slot_score && occupantOff(s, placed_now) && colourMatches(members[m], pc.pose)))
            f = {true, pc.pose, pc.score};
        }
      }
    }
    // Rows: members, then one dummy per slot (a slot left empty); columns: slots, then one dummy per member
    // (a member left without a slot).
    // A member the previous arrangement does not place (found gone, or never seen) is charged more than any
    // member it does place could move to any slot here: it comes back only at a place none of those fills.
    std::vector<double> motion(nm * ns, 0.0);
    double longest = 0.0;
    for (std::size_t m = 0; m < nm; ++m)
      if (const Placement* before = previous.find(members[m]))
        for (std::size_t s = 0; s < ns; ++s)
          if (fill[m * ns + s].ok) longest = std::max(longest, motion[m * ns + s] = motionOf(*before, fill[m * ns + s].pose, params));
    for (std::size_t m = 0; m < nm; ++m)
      if (params.least_motion && !previous.find(members[m]))
        for (std::size_t s = 0; s < ns; ++s) motion[m * ns + s] = params.unseen_motion + longest;
    std::vector<double> colour(nm * ns, 0.0);
    for (std::size_t m = 0; m < nm; ++m)
      for (std::size_t s = 0; s < ns; ++s)
        if (fill[m * ns + s].ok)
          if (const std::optional<double> d = colourOff(members[m], fill[m * ns + s].pose))
            colour[m * ns + s] = params.colour_weight * std::max(0.0, *d - params.colour_noise);
    // The slot a member holds at its previous pose (its own placement there), or ns.
    std::vector<std::size_t> home(nm, ns);
    for (std::size_t s = 0; s < ns; ++s)
      if (slots[s].occupant) {
        const Placement* before = previous.find(slots[s].occupant);
        if (before && withinMotion(before->pose, slots[s].pose, params.unmoved_distance, params.unmoved_yaw))
          home[indexOf(slots[s].occupant)] = s;
      }
    // Pinned: a member at its previous pose that explains scan points there (its own slot) and shows its
    // colour there keeps that slot.
    std::vector<std::size_t> pinned_slot(nm, ns);
    for (std::size_t m = 0; m < nm && params.pin_unmoved; ++m)
      if (home[m] < ns && colour[m * ns + home[m]] == 0.0) pinned_slot[m] = home[m];
    for (std::size_t s = 0; s < ns; ++s)
      if (slots[s].occupant && swapped_across.count(slots[s].occupant)) pinned_slot[indexOf(slots[s].occupant)] = s;
    // Swaps the colours show at both places: the pair's stay fills go, and each is pinned to the other's place.
    std::vector<Home> homes;
    std::vector<std::size_t> home_member;  // homes[i] is members[home_member[i]]'s
    for (std::size_t m = 0; m < nm; ++m)
      if (home[m] < ns) {
        homes.push_back({members[m], slots[home[m]].pose, colourOff(members[m], slots[home[m]].pose)});
        home_member.push_back(m);
      }
    for (const ColourSwap& w : colourSwaps(homes, proposals, params, colourOff, [](std::int32_t, std::int32_t) { return true; })) {
      const std::size_t a = home_member[w.a], b = home_member[w.b], sa = home[a], sb = home[b];
      fill[a * ns + sa].ok = fill[b * ns + sb].ok = false;
      fill[a * ns + sb] = {true, w.a_at_b.pose, w.a_at_b.score};
      fill[b * ns + sa] = {true, w.b_at_a.pose, w.b_at_a.score};
      colour[a * ns + sb] = params.colour_weight * std::max(0.0, w.a_off - params.colour_noise);
      colour[b * ns + sa] = params.colour_weight * std::max(0.0, w.b_off - params.colour_noise);
      motion[a * ns + sb] = motionOf(*previous.find(members[a]), w.a_at_b.pose, params);
      motion[b * ns + sa] = motionOf(*previous.find(members[b]), w.b_at_a.pose, params);
      pinned_slot[a] = sb;  // the colours say who stands at each place: pinned there, as an unmoved member
      pinned_slot[b] = sa;
      log::debug("assignLookalikes: uids ", members[a], " and ", members[b], " swapped (colour gain ", w.gain, ")");
    }
    const auto pinnedBySomeoneElse = [&](std::size_t m, std::size_t s) {
      for (std::size_t o = 0; o < nm; ++o)
        if (o != m && pinned_slot[o] == s) return true;
      return false;
    };
    std::vector<double> cost(n * n, 0.0);
    for (std::size_t m = 0; m < nm; ++m)
      for (std::size_t s = 0; s < ns; ++s) {
        const bool allowed = fill[m * ns + s].ok && (pinned_slot[m] == ns || pinned_slot[m] == s) && !pinnedBySomeoneElse(m, s);
        cost[m * n + s] = allowed ? motion[m * ns + s] + colour[m * ns + s] - kFill + (slots[s].occupant == members[m] ? 0.0 : kSwitch)
                                  : kInfeasible;
      }
    // A pinned member is never left without its slot.
    for (std::size_t m = 0; m < nm; ++m)
      if (pinned_slot[m] < ns)
        for (std::size_t d = ns; d < n; ++d) cost[m * n + d] = kInfeasible;
    const std::vector<std::size_t> col_of = minCostAssignment(cost, n);

    bool changes = false;
    for (std::size_t m = 0; m < nm; ++m) {
      const bool has_slot = col_of[m] < ns && fill[m * ns + col_of[m]].ok;
      if (has_slot ? slots[col_of[m]].occupant != members[m] : [&] {
            const Placement* c = res.arrangement.find(members[m]);
            return c && holdsPlace(*c);  // its slot went to another member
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
      if (!holdsPlace(p) &&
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
  // One decision per uid, the last (a member swapped across classes may be matched again in its class).
  std::stable_sort(res.changed.begin(), res.changed.end(), [](const LookalikeDecision& a, const LookalikeDecision& b) { return a.uid < b.uid; });
  std::vector<LookalikeDecision> last;
  for (const LookalikeDecision& d : res.changed) {
    if (!last.empty() && last.back().uid == d.uid) last.back() = d;
    else last.push_back(d);
  }
  res.changed = std::move(last);
  return res;
}

}  // namespace rescan::arrange
