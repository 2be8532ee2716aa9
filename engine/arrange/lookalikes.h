#pragma once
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
#include <cstdint>
#include <vector>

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

}  // namespace rescan::arrange
