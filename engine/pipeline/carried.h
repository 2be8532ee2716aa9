#pragma once
// Objects carried on moved furniture (books on a desk, a lamp on a night stand): a pass between the
// arrangement and transfer of the inductive step (step.h).
//
// The arrangement scores every object on its own, so a small object whose support moved far keeps its old
// (now empty) place: staying scores hysteresis 1 against about h = 0.4 after a long move, and its few
// coverage voxels and its geometry score at the right place do not make up for it. This pass infers which
// objects rest on which (from the previous arrangement and the model geometry only, never the scan's
// labels) and, for every support whose chosen pose differs from its previous one, proposes its children the
// pose the support's motion carries them to,
//   T_child_new = T_support_new * T_support_old^-1 * T_child_old,
// refined by gravity-constrained ICP against the scan, plus the child's own proposals that rest on the
// support's new footprint. The best of these replaces the child's chosen placement (or adds it, when the
// arrangement left the child out) only when the scan agrees: its 1 cm score (of the child's points above
// its base) is above `min_score` and at least `min_gain` above the chosen pose's score. An applied
// placement's score is the 1 cm score of all its points, as the proposals'. A child taken off its support therefore stays where the
// arrangement put it (or absent): nothing is invented on an empty support top.
// Deterministic for its inputs; chains (a box on a box on a desk) are handled bottom up.
#include <cstdint>
#include <vector>

#include "engine/core/model.h"
#include "engine/core/proposal.h"
#include "kernels/device_field.h"
#include "kernels/icp_step.h"
#include "kernels/score_poses.h"

namespace rescan::pipeline {

struct SupportParams {
  double contact = 0.05;         // metres: the child's posed bottom within this of the support's surface under it
  double footprint_margin = 0.02;  // metres: the child's footprint centre lies in the support's object-frame
                                   // x-z box grown by this
  double min_height = 0.10;      // metres: that surface is at least this above the support's own bottom
                                 // (so objects on the floor between a table's legs are not "on" the table)
};

struct SupportRelation {
  std::int32_t child = 0;
  std::int32_t support = 0;
  double bottom = 0.0;   // the child's posed bottom (min y), metres, scan frame of the arrangement
  double surface = 0.0;  // the support's surface under the child (max y of its points there), metres
};

// Which dynamic object of `arrangement` rests on which (each child on at most one support: the one with the
// highest surface, ties by the lower uid), from the posed model geometry. Sorted by the child's bottom, then
// uid, so a support always comes before anything resting on it. Static objects are never supports or
// children. Throws InvalidArgument for a placement whose uid `model` lacks or bad parameters.
std::vector<SupportRelation> inferSupports(const TemporalModel& model, const Arrangement& arrangement,
                                           const SupportParams& params = {});

struct CarryParams {
  bool enabled = true;              // off: the arrangement's placements are used as they are
  SupportParams support;
  double moved_distance = 0.03;     // metres on the floor: a support farther than this from its previous
  double moved_yaw = 0.0873;        //   pose (or turned by more than this, radians) moved
  double min_score = 0.40;          // score in [0, 1]: a carried pose must score above this (propose keep_2cm)
  double min_gain = 0.15;           // score: ... and above the chosen pose's score by at least this
  double skip_bottom = 0.02;        // metres: the decision scores only the child's points this far above
                                    // its bottom (its base lies on the support top, which the scan shows
                                    // whether or not the child is there); all points when too few remain
  double proposal_radius = 0.60;    // metres on the floor: the child's proposals this close to the carried
                                    // pose are tried too (a support placed a little off)
  double duplicate_distance = 0.20; // metres on the floor: another placed object of the child's class this
                                    // close to the carried pose explains it already (no carry)
  kernels::IcpRefineParams icp{};   // refinement of the carried pose (2 cm level)
  kernels::ScoreParams score{};     // as the proposals' (the chosen poses' scores are compared with it)
  std::uint64_t seed = 0;           // Poisson levels of the objects: the proposals' seed
};

struct CarryDecision {
  std::int32_t child = 0;
  std::int32_t support = 0;
  Pose carried;                 // the best pose tried (scan frame)
  double carried_score = 0.0;   // its 1 cm score, points above the child's base only (skip_bottom)
  double chosen_score = 0.0;    // the arrangement's pose's, the same way (0 when the child was left out)
  bool was_placed = false;      // the arrangement had placed the child
  bool applied = false;         // the child now rests on its support's new pose
};

struct CarryResult {
  Arrangement arrangement;              // `chosen` with the applied decisions, placements sorted by uid
  std::vector<SupportRelation> relations;  // inferred from `previous`
  std::vector<CarryDecision> decisions;    // one per relation whose support moved, in relation order
  std::size_t applied = 0;
  double seconds = 0.0;
};

// `previous`: A_{i-1}; `chosen`: the arrangement's A_i (same model); `field`: the new scan's field;
// `proposals`: the proposal set of the step (optional; null: only the carried pose is tried).
// Throws InvalidArgument for uids the model lacks or bad parameters; the kernels' errors otherwise.
CarryResult carryOnSupports(const TemporalModel& model, const Arrangement& previous, const Arrangement& chosen,
                            const kernels::DeviceField& field, const ProposalSet* proposals,
                            const CarryParams& params = {});

// Poorly explained placements (re-identification): an object of the previous arrangement that the
// arrangement put at a pose the scan hardly supports (score below `poor_score`: typically its old, now empty
// place, kept by hysteresis) or left out, while one of its own proposals scores well elsewhere. Taking that
// proposal instead is what a person would do; without it the object's real points become a "new" object of
// the same class. A proposal is taken only when it scores above `min_score` and `min_gain` above the chosen
// pose, and when no other placed dynamic object already occupies it (posed bounding boxes overlapping by
// more than `max_overlap` of the smaller one), so lookalikes that are placed keep their points.
struct RescueParams {
  bool enabled = true;          // off: the arrangement's placements are used as they are
  double poor_score = 0.60;     // score: placements scoring below this (and objects left out) are looked at
  double min_score = 0.60;      // score: the proposal taken scores above this
  double min_gain = 0.30;       // score: ... and at least this above the chosen placement's
  double max_overlap = 0.25;    // fraction of the smaller posed bounding box (shrunk by `contact` per side);
                                //   1: no occupancy check (the intersection idea off, as its ablation row)
  double contact = 0.02;        // metres: boxes that merely touch (a lamp on a night stand) do not overlap
};

struct RescueDecision {
  std::int32_t uid = 0;
  Pose pose;                    // the proposal taken
  double score = 0.0;           // its score
  double chosen_score = 0.0;    // the arrangement's placement's score (0 when left out)
  bool was_placed = false;
};

struct RescueResult {
  Arrangement arrangement;      // `chosen` with the rescued placements, sorted by uid
  std::vector<RescueDecision> rescued;  // by uid
};

// `previous`: A_{i-1}; `chosen`: the arrangement's A_i; `proposals`: the step's proposal set (scores as the
// placements'). Objects are looked at in uid order, each against the placements as they are by then.
// Throws InvalidArgument for uids the model lacks or bad parameters.
RescueResult rescuePoorPlacements(const TemporalModel& model, const Arrangement& previous, const Arrangement& chosen,
                                  const ProposalSet& proposals, const RescueParams& params = {});

// Lookalikes (identity by least motion): objects of one class that the scan cannot tell apart, a set of
// identical chairs, are matched to the places the scan shows them so that they move as little as possible
// in all. The arrangement scores each object on its own, so when one chair moved and another was taken
// away it may move the far one and leave the near one on its old, now empty place; and when a table moved
// and a lookalike table appeared, it may move the old table to the new one's place, leaving its own points
// to become a "new" object. Places (slots): the class's placements that explain scan points (score at least
// `slot_score`) and its members' proposals that score at least `proposal_score` where no placed object is
// (boxes as RescueParams). A member fills a slot with its own placement there, or with its own proposal
// within `match_radius` of it scoring at least the slot's score less `score_tolerance` (the scan explains
// it about as well there: that is what "alike" means here; the models' extents are no test, as models cut
// from one view of identical chairs differ by 0.2 m). The matching fills as many slots as it can and, among those matchings, moves the
// members least (floor distance plus `yaw_weight` per radian from their previous poses, plus
// `unseen_motion` for a member the previous scan did not show). A member left
// without a slot keeps a placement no slot took (a poorly explained one) and is left out otherwise.
// Unmoved members keep their places: staying costs nothing.
struct LookalikeParams {
  bool enabled = true;              // off: the placements as they are
  double slot_score = 0.40;         // score: a placement scoring at least this explains scan points
  double proposal_score = 0.70;     // score: an unoccupied proposal scoring at least this is a slot too
  double score_tolerance = 0.05;    // score: a member's proposal fills a slot scoring down to this below it
                                    //   (0.15 let a different lamp of the class, scoring 0.14 lower, take a
                                    //   lamp's place: docs/arrangement.md "Lookalikes")
  double match_radius = 0.25;       // metres on the floor: a proposal this close to a slot is at that slot
  double yaw_weight = 0.2;          // metres of motion charged per radian of yaw
  double unseen_motion = 3.0;       // metres charged on top to a member the previous scan did not show (left
                                    //   out, or placed scoring below slot_score: most likely taken away)
  double max_overlap = 0.25;        // as RescueParams: an unoccupied proposal's box overlaps no placed
  double contact = 0.02;            //   object's by more than this (fraction; boxes shrunk by contact, metres;
                                    //   1: no check)
  bool least_motion = true;         // off: the matching fills as many slots as it can and keeps the
                                    //   arrangement's choices otherwise (the hysteresis idea off)
};

struct LookalikeDecision {
  std::int32_t uid = 0;
  bool was_placed = false;      // placed by the arrangement (and the passes before)
  bool placed = false;          // placed now (false: left out, its slot went to a lookalike)
  Pose pose;                    // the new pose (placed)
  double score = 0.0;           // its score
  std::int32_t slot_of = 0;     // uid whose placement the slot was (0: an unoccupied proposal)
};

struct LookalikeResult {
  Arrangement arrangement;      // `chosen` with the decisions applied, placements sorted by uid
  std::vector<LookalikeDecision> changed;  // members whose placement changed, by uid
};

// `previous`: A_{i-1}; `chosen`: the arrangement's A_i (after rescue); `proposals`: the step's proposal set.
// Members: the dynamic objects with geometry that `previous` or `chosen` places, grouped by class.
// Deterministic. Throws InvalidArgument for uids the model lacks or bad parameters.
LookalikeResult assignLookalikes(const TemporalModel& model, const Arrangement& previous, const Arrangement& chosen,
                                 const ProposalSet& proposals, const LookalikeParams& params = {});

}  // namespace rescan::pipeline
