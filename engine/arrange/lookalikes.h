#pragma once
// Lookalikes, identity by least motion (docs/arrangement.md, "Lookalikes"): the dynamic objects of one class
// are matched to the places (slots) the scan shows that class at, their placements that explain scan points
// and their unoccupied well-scoring proposals, so that as many slots as possible are filled and, among those
// matchings, the members move least from their previous poses. A member fills a slot with its placement there
// or with its own proposal near it scoring within `score_tolerance` of the slot's score. Unmoved members keep
// their places; a member left without a slot keeps a placement no slot took, or is left out.
#include <cstdint>
#include <vector>

#include "engine/arrange/appearance.h"
#include "engine/core/model.h"
#include "engine/core/proposal.h"

namespace rescan::arrange {

struct LookalikeParams {
  bool enabled = true;              // off: the placements as they are
  double slot_score = 0.40;         // score: a placement scoring at least this explains scan points
  double proposal_score = 0.70;     // score: an unoccupied proposal scoring at least this is a slot too
  double score_tolerance = 0.05;    // score: a member's proposal fills a slot scoring down to this below it
                                    //   (docs/arrangement.md "Lookalikes" says why not more)
  double match_radius = 0.25;       // metres on the floor: a proposal this close to a slot is at that slot
  double yaw_weight = 0.2;          // metres of motion charged per radian of yaw
  double unseen_motion = 3.0;       // metres charged on top to a member the previous arrangement placed
                                    //   scoring below slot_score (most likely taken away); one it left out
                                    //   (found gone, or never seen) is charged this plus the longest move
                                    //   any member it placed could make to a slot, so it returns only to a
                                    //   place no member seen there fills
  double max_overlap = 0.25;        // as RescueParams: an unoccupied proposal's box overlaps no placed
  double contact = 0.02;            //   object's by more than this (fraction; boxes shrunk by contact, metres;
                                    //   1: no check)
  bool least_motion = true;         // off: the matching fills as many slots as it can and keeps the
                                    //   arrangement's choices otherwise (the hysteresis idea off)
  // Appearance (with an Appearance given): a member whose colour in the previous scan differs from the
  // colour the new scan shows at a slot is charged colour_weight metres per unit of the difference beyond
  // colour_noise (mean RGB in [0, 1], Euclidean; a rescan's white balance shifts it by a few hundredths,
  // two paints of one kind by 0.1-0.5), so ids follow colour where shape and place cannot tell.
  double colour_weight = 20.0;      // metres per unit of colour difference
  double colour_noise = 0.08;       // colour difference charged nothing
  // A member showing its colour (within colour_noise) at a slot whose occupant shows another colour there
  // (beyond twice colour_noise) fills it with any proposal scoring at least slot_score (score_tolerance does
  // not apply): the colours tell who stands there. Only where the occupant stands at its previous pose (a
  // swap) or the member's own placement explains scan points (slot_score, or pin_score at its previous pose).
  // A member the arrangement placed at its previous pose (within these; the step sets them from
  // StepParams::unmoved_distance / unmoved_yaw) scoring at least slot_score, whose colour there (with an
  // Appearance) differs from its previous colour by no more than colour_noise, keeps that slot: its old
  // place still explains the scan, so no other member takes it and it fills no other slot, whatever the
  // matching does with its neighbours (without this, filling one more slot elsewhere could move it away).
  bool pin_unmoved = true;
  // Two members each placed at its previous pose, each with a proposal at the other's place scoring at least
  // slot_score, swap places when the colours say so at the two places together: each member shows its own
  // colour at the other's place closer than the occupant there does by `swap_colour_gain` in sum (mean RGB
  // differences, as colour_noise), and neither place says the opposite by more than a quarter of that.
  // Paints of one kind closer than colour_noise then still tell the two apart, where each place alone would
  // not; a lookalike that stayed shows its own colour best at its own place, so two unmoved objects do not
  // pass. The same test runs across classes first (a new object's class is a guess from its extents); a
  // pair swapped there is pinned to the places it took in its own class's matching. 0 or above 1: off.
  double swap_colour_gain = 0.08;
  double pin_score = 0.25;          // score: a member at its previous pose scoring at least this (below
                                    //   slot_score: a place the scan sees only in part) still holds it
  double unmoved_distance = 0.03;   // metres on the floor
  double unmoved_yaw = 0.0873;      // radians (5 degrees)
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
// `appearance`: colour evidence (optional; engine/arrange/appearance.h).
LookalikeResult assignLookalikes(const TemporalModel& model, const Arrangement& previous, const Arrangement& chosen,
                                 const ProposalSet& proposals, const LookalikeParams& params = {},
                                 const Appearance* appearance = nullptr);

}  // namespace rescan::arrange
