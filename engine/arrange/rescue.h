#pragma once
// Re-identification of poorly explained placements, a pass after the arrangement (docs/arrangement.md,
// "Rescue"): an object of the model placed with a score below `poor_score`, or left out (of this arrangement,
// or of the previous one: gone at an earlier step and seen again), takes
// its own best proposal instead when that scores above `min_score`, at least `min_gain` above the chosen
// pose, no other placed dynamic object occupies it (posed boxes overlapping by more than `max_overlap`), and,
// with colour evidence, the scan there shows the object's colour. An object placed on another colour takes
// any better proposal showing its own. Occupants that the scan hardly supports give way to an object that
// fits their place far better (`displace_gain`), and are then looked at again.
#include <cstdint>
#include <vector>

#include "engine/arrange/appearance.h"
#include "engine/core/model.h"
#include "engine/core/proposal.h"

namespace rescan::arrange {

struct RescueParams {
  bool enabled = true;          // off: the arrangement's placements are used as they are
  double poor_score = 0.60;     // score: placements scoring below this (and objects left out) are looked at
  double min_score = 0.60;      // score: the proposal taken scores above this
  double min_gain = 0.30;       // score: ... and at least this above the chosen placement's
  double max_overlap = 0.25;    // fraction of the smaller posed bounding box (shrunk by `contact` per side);
                                //   1: no occupancy check (the intersection idea off, as its ablation row)
  double contact = 0.02;        // metres: boxes that merely touch (a lamp on a night stand) do not overlap
  // With an Appearance: a proposal whose scan points' mean colour is further than this from the object's
  // reference colour (mean RGB in [0, 1], Euclidean) is another object, however well the shape fits (a
  // bag on a box's side, a whiteboard-sized patch of clutter). A rescan's colour balance moves a colour by
  // a few hundredths and two paints of a kind differ by less than colour_noise (0.08, lookalikes.h); on
  // cluttered rooms 17 of the 18 rescues beyond 0.2 took the wrong object, 28 of the 33 within 0.06 the
  // right one. 3 or more: off.
  double max_colour_off = 0.20;
  // score: an object placed well (at least `poor_score`) takes a proposal scoring at least this above its
  // placement when objects occupy it and every one of them is placed there below `poor_score`, scores at
  // least `min_gain` below the proposal, and has at least the share of its posed box that its score says
  // covered by the proposal's: the one that fits a place far better holds it (a hidden object's model laid
  // over another of its class, whose own model fits there), while a prop fitting on a table does not
  // displace the table. Objects placed poorly, or left out, displace such occupants too (with `min_gain`),
  // except occupants of their own class (the lookalike and carry passes decide between two of a kind).
  // The displaced objects are then looked at once more as left out. Above 1: off (no one is displaced).
  double displace_gain = 0.10;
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
  std::vector<RescueDecision> rescued;  // in the order taken
  std::vector<std::int32_t> displaced;  // uids that gave way to a rescued object (then rescued themselves, or left out)
};

// `previous`: A_{i-1}; `chosen`: the arrangement's A_i; `proposals`: the step's proposal set (scores as the
// placements'); `appearance`: colour evidence (optional). Objects are looked at in uid order, each against the placements as they are by then.
// Throws InvalidArgument for uids the model lacks or bad parameters.
RescueResult rescuePoorPlacements(const TemporalModel& model, const Arrangement& previous, const Arrangement& chosen,
                                  const ProposalSet& proposals, const RescueParams& params = {},
                                  const Appearance* appearance = nullptr);

}  // namespace rescan::arrange
