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
#include "kernels/propose/device_field.h"
#include "kernels/propose/icp_step.h"
#include "kernels/propose/score_poses.h"

namespace rescan::arrange {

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
}  // namespace rescan::arrange
