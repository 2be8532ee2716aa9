#pragma once
// Objects that stayed, a pass after the arrangement (docs/arrangement.md, "Stay"): an object of the previous
// arrangement whose previous pose still explains the scan about as well as the pose the arrangement chose
// (its history candidate scores above `min_score` and at least the chosen pose's score less `tolerance`)
// keeps its previous pose exactly, unless another placed dynamic object moved into that place (posed boxes
// overlapping by more than `max_overlap`; neighbours at their own previous poses stood there before and do
// not count). An object the arrangement left out returns to its previous
// pose on the same terms, scored against nothing. A placement within the unmoved tolerance of its previous
// pose, or one turned in place onto itself (the same surface, see coincide_fraction), takes the previous
// pose exactly. An object the arrangement left out (or kept at its previous pose on a
// poorer score) whose previous place the scan did not see keeps its previous pose and score. Its place is its
// column: the posed box grown by `unseen_margin`, down to the floor. Where next to none of the column's
// footprint cells that held a point before hold one now, the rescan missed that region; a removed object's
// column shows what it hid (the floor, the desk top under it) over the whole footprint. Absence of evidence is not a removal. A move is reported only where the evidence for the old
// place is gone or clearly worse: pose noise (a bin turned about its own axis, an ICP nudge) is not a move,
// and the neighbours of what moved keep their ids and points.
#include <cstdint>
#include <vector>

#include "engine/arrange/appearance.h"
#include "engine/core/model.h"
#include "engine/core/point_cloud.h"
#include "engine/core/proposal.h"

namespace rescan::arrange {

struct StayParams {
  bool enabled = true;          // off: the arrangement's placements are used as they are
  double min_score = 0.45;      // score: the previous pose must score above this (the old place still explains the scan)
  double tolerance = 0.05;      // score: ... and at least the chosen pose's score less this
  // An object the arrangement only turned or nudged in place (its posed bounding box's centre within this
  // of the old one's on the floor) stays with its previous pose scoring at least the chosen less
  // `in_place_tolerance`: a near-symmetric bin or table scores nearly as well turned, its points are the
  // same either way, and a real in-place turn of an asymmetric object (a chair's back to the wall) costs
  // its old pose far more than that.
  double in_place_distance = 0.10;   // metres
  double in_place_tolerance = 0.15;  // score
  double in_place_min_score = 0.60;  // score: ... when that previous pose scores above this (below, the rescue pass may
                                     //   find the object elsewhere: RescueParams::poor_score)
  // A placement in place (box centre within in_place_distance) that puts at least `coincide_fraction` of the
  // object's model points within `coincide_distance` of where its previous pose put them is that pose: the
  // scan cannot tell the two apart (a round lamp turned by any angle, a square table by 90 degrees). Above 1:
  // off.
  double coincide_distance = 0.03;   // metres
  double coincide_fraction = 0.9;
  // ... or one whose previous pose puts at least `still_fraction` times as many of the object's model points
  // within `still_distance` of a scan point as the chosen pose does: by distance alone the two explain the
  // scan about equally, and what favours the turn is the normals, which on a small object at 2-3 cm spacing
  // (a book, a bin) are too noisy to tell its yaw. A chair really turned in place leaves much of its old
  // surface empty. Needs the scan; above 1: off. The step sets still_distance to at least
  // StepParams::link_spacings scan spacings. Either way the object keeps the better of the two scores.
  double still_distance = 0.03;      // metres
  double still_fraction = 0.75;
  double absent_min_score = 0.60;  // score: an object left out returns only when its previous pose scores above this
  double max_overlap = 0.25;    // fraction of the smaller posed bounding box (shrunk by `contact` per side);
                                //   1: no occupancy check (the intersection idea off, as its ablation row)
  double contact = 0.02;        // metres: boxes that merely touch do not overlap
  // A placement this close to its previous pose is the previous pose, whatever the scores (the step sets
  // both from StepParams::unmoved_distance / unmoved_yaw, the one tolerance for "unmoved" everywhere).
  double unmoved_distance = 0.03;  // metres on the floor
  double unmoved_yaw = 0.0873;     // radians (5 degrees)
  // Unseen places (needs the scan and the previous segmented scan; off without them).
  bool keep_unseen = true;
  double unseen_margin = 0.05;        // metres: the posed box grown by this on every side, then down to the floor
  double unseen_cell = 0.05;          // metres: footprint cells (counted, not points: any density reads the same)
  double unseen_fraction = 0.1;       // unseen: at most this fraction of the cells the previous scan saw are seen
  // Partly seen: at most `partly_seen_fraction` of those cells seen (something stands in front of it now),
  // and the previous pose explains what is seen, scoring at least `partly_seen_score` times that fraction (a
  // place the object left shows the floor it hid, and scores a fifth of the seen fraction or less). Kept as
  // an unseen one, when settled there: given there at step 0, or at that pose in the arrangement before the
  // previous one too (the model's arrangements). partly_seen_fraction at or below unseen_fraction: off.
  double partly_seen_fraction = 0.5;
  double partly_seen_score = 0.35;
  // An object the arrangement moved whose previous place the scan did not see (as above, not even in part)
  // stays there too when, with an Appearance given, the scan's colour at the chosen place is more than this
  // from the object's own (mean RGB in [0, 1], as RescueParams::max_colour_off): it would take another
  // object's points there on shape alone. 3 or more: off.
  double max_colour_off = 0.20;
};

struct StayDecision {
  std::int32_t uid = 0;
  Pose chosen;                  // the arrangement's pose (identity when left out)
  double chosen_score = 0.0;    // its score (0 when left out)
  double history_score = 0.0;   // the previous pose's score, now the placement's
  bool was_placed = false;
  bool unseen = false;          // left out, its place not seen by the scan: kept at the previous pose and score
  std::size_t cells_now = 0, cells_before = 0;  // unseen ones: footprint cells the scan / previous scan saw
};

struct StayResult {
  Arrangement arrangement;      // `chosen` with the stayers at their previous poses, sorted by uid
  std::vector<StayDecision> kept;  // by uid
};

// `previous`: A_{i-1}; `chosen`: the arrangement's A_i; `proposals`: the step's proposal set, whose
// from_history candidates carry the previous poses' scores. Objects are looked at in uid order, each against
// the placements as they are by then. `scan` (the new scan, model frame) and `previous_scan` (the previous
// segmented scan) are for the unseen rule, which is off when either is null; `appearance` (optional) for
// its colour test of moved objects. Throws InvalidArgument for uids the model lacks or bad parameters.
StayResult keepStayers(const TemporalModel& model, const Arrangement& previous, const Arrangement& chosen,
                       const ProposalSet& proposals, const StayParams& params = {}, const PointCloud* scan = nullptr,
                       const PointCloud* previous_scan = nullptr, const Appearance* appearance = nullptr);

}  // namespace rescan::arrange
