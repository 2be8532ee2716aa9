#pragma once
// One inductive step of Rescan (paper section 3, docs/stages.md): from the temporal model M_{i-1} and a new
// scan S_i to a segmentation of S_i whose instance ids are the model's uids, and the updated model M_i.
//   registration (the scan into the model's frame, engine/register/registration.h) -> pose proposal -> static structure -> arrangement optimisation -> stay, rescue, lookalikes, carry (the passes
//   that finish it) -> segmentation transfer -> graph-cut smoothing -> label fill -> fusion and model update
// No GPU, OpenVDB or Embree type is visible here: the Vulkan context is forward-declared and passed through
// (nullptr = CPU reference kernels).
//
// Unmoved objects keep their labels exactly (docs/transfer.md, "Unmoved objects"): given the previous step's
// segmented scan, every object placed within `unmoved_distance` / `unmoved_yaw` of its previous pose, and all
// static structure, transfer their labels from their own points in that scan and from their model geometry
// (the parts that scan missed); only objects that moved, appeared or changed transfer from their model
// geometry alone.
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/arrange/arrangement.h"
#include "engine/arrange/carry.h"
#include "engine/arrange/lookalikes.h"
#include "engine/arrange/placements.h"
#include "engine/arrange/rescue.h"
#include "engine/arrange/static_structure.h"
#include "engine/arrange/stay.h"
#include "engine/core/model.h"
#include "engine/core/motion.h"
#include "engine/core/point_cloud.h"
#include "engine/propose/propose.h"
#include "engine/points/colour_gain.h"
#include "engine/register/registration.h"
#include "engine/transfer/label_fill.h"
#include "engine/transfer/model_update.h"
#include "engine/transfer/smoothing.h"
#include "engine/transfer/transfer.h"
#include "engine/transfer/vanished.h"

namespace rescan::gpu {
class Context;
}

namespace rescan::pipeline {

struct StepParams {
  // The scan into the model's frame first (engine/register/registration.h); registration.enabled = false
  // for scans already in it. Its floor and walls are found with `statics` below.
  registration::RegisterParams registration;
  // Colour balance (engine/points/colour_gain.h): the scan's per-channel gain against the model's static
  // structure, and the previous segmented scan's, divided out of the colours the stages compare (lookalike
  // colours, lost objects found again) and fuse. false: colours as scanned.
  bool colour_balance = true;
  points::ColourGainParams colour_gain;
  propose::ProposeParams propose;
  arrange::StaticParams statics;    // statics.oracle_from_labels: ORACLE mask from the scan's GT (comparison only)
  // The paper's arrangement (weights {2.0, 0.3, 1.0, 1.8}), except that an object of the previous
  // arrangement left out scores the hysteresis of a long move (0.4, energy.h HysteresisParams::absent)
  // instead of not counting (docs/arrangement.md "Weights" has the measurements). A term that
  // `arrange.enabled` switches off is off in the passes too: no intersection, no occupancy checks in the
  // stay, rescue and lookalike passes (max_overlap 1); no hysteresis, no stay pass and no least-motion
  // matching of lookalikes (LookalikeParams::least_motion).
  arrange::ArrangeParams arrange = [] {
    arrange::ArrangeParams a;
    a.hysteresis.absent = 0.4;
    return a;
  }();
  // Each pose candidate's score weighed by the colour the scan shows there against the object's own
  // (engine/arrange/appearance.h), before the arrangement: the arrangement and every pass after it compare
  // these scores. colour_score.enabled = false: shape alone.
  arrange::ColourScoreParams colour_score;
  // Objects resting on a support that moved (engine/arrange/carry.h), after the arrangement; its seed, score and icp
  // are taken from `propose` and its moved_distance / moved_yaw from unmoved_distance / unmoved_yaw, so
  // its scores compare with the proposals'. carry.enabled = false: the arrangement's placements as they are.
  arrange::CarryParams carry;
  // Objects whose previous pose still explains the scan keep it exactly (engine/arrange/stay.h), the first
  // pass after the arrangement.
  arrange::StayParams stay;
  // Poorly explained placements re-identified from the proposals (engine/arrange/rescue.h), after the stay
  // pass.
  arrange::RescueParams rescue;
  // Lookalikes matched to the places the scan shows them by least motion (engine/arrange/lookalikes.h),
  // after the rescue.
  arrange::LookalikeParams lookalike;
  // Moves without evidence at the new place left out (engine/arrange/placements.h), the last pass, after
  // the carry; its unmoved_distance / unmoved_yaw are taken from unmoved_distance / unmoved_yaw.
  arrange::MoveEvidenceParams move_evidence;
  transfer::TransferParams transfer;
  transfer::SmoothParams smooth;
  bool smooth_enabled = true;       // graph-cut smoothing of the transferred labels
  // Objects the arrangement kept that the segmentation (after label fill) gives next to none of their previous points,
  // at a place the scan saw, are left out: gone (engine/transfer/vanished.h). Needs StepInput::previous_scan.
  transfer::VanishParams vanish;
  transfer::FillParams fill;        // static fill and growth of the labels transfer leaves out (label_fill.h)
  transfer::UpdateParams update;
  bool update_enabled = true;       // geometry fusion and new objects (off: the model keeps its geometry)
  bool keep_unmoved_labels = true;  // see the header comment; needs StepInput::previous_scan
  // Closer to the previous pose than both counts as unmoved (metres on the floor, radians): the change
  // report's "moved" (MotionTolerance, engine/core/motion.h), whose defaults these are.
  double unmoved_distance = MotionTolerance{}.distance;
  double unmoved_yaw = MotionTolerance{}.yaw;
  // A new object "appeared" only where the previous segmented scan held a point in at least this fraction
  // of the floor cells (seen_cell metres) its points fill; elsewhere the change report says "seen" (see
  // ObjectChange). 0: every new object appeared. Needs StepInput::previous_scan.
  double seen_fraction = 0.5;
  double seen_cell = 0.05;  // metres
  // Scan density (docs/stages.md, "Scan density"): the radii that link scan points to one another grow with
  // the scan's median point spacing s, so that a 2-3 cm scan is linked as a 1 cm one is: label fill's
  // grow_link and new objects' component_radius become max(their value, link_spacings * s). 0: as given.
  // (The smoothing graph's search grid also becomes 3 s, SmoothParams::index_cell: speed only, the graph is
  // the same.)
  double link_spacings = 2.0;
  // The minimum and maximum point counts of scan pieces (a new object's min_new_points, the pieces
  // re-identified or stacked, the static fill's planes, the label fill's largest piece, a vanished object's
  // points, a fused segment) are given for scans count_spacing metres apart; at spacing s each becomes
  // count x (count_spacing / s)^2, the same surface area. 0: as given.
  double count_spacing = 0.025;
};

struct StepInput {
  const TemporalModel* model = nullptr;         // M_{i-1}, with at least one arrangement
  const PointCloud* scan = nullptr;             // S_i, scan frame; labels, if any, are never read
  const PointCloud* previous_scan = nullptr;    // S_{i-1} with its class_id/instance_id labels (optional)
  std::string scan_name;                        // recorded in the new arrangement
  std::function<void(std::string_view stage)> on_stage;  // called as each stage starts (progress), optional
};

// kSeen: a new object where the previous scan did not look (it may have stood there all along), which is
// no evidence of a change.
enum class ChangeKind { kUnchanged, kMoved, kAppeared, kDisappeared, kSeen };
std::string_view changeKindName(ChangeKind kind);  // "unchanged", "moved", "appeared", "disappeared", "seen"

// What a person re-scanning a room wants to know first: every object that moved, appeared or disappeared,
// from where to where. An object the previous arrangement lacks but an earlier one placed (gone a step,
// found again) is set against its latest earlier pose: moved or unchanged, not appeared. A new object
// appeared only where the previous scan saw at least `StepParams::seen_fraction` of its floor footprint;
// elsewhere it is `seen`. Positions are the object frame's origin (the x-z centroid of the object's points in
// the scan that first showed it), yaws are relative to the object's orientation then.
struct ObjectChange {
  std::int32_t uid = 0;
  std::int32_t class_id = 0;
  ChangeKind kind = ChangeKind::kUnchanged;
  double distance = 0.0;   // metres on the floor between the previous and the new pose (moved, unchanged)
  double seen_before = 1.0;  // appeared, seen: share of its floor footprint the previous scan saw (1 without one)
  double yaw_deg = 0.0;    // degrees of rotation about +Y, in (-180, 180] (moved, unchanged)
  std::optional<FloorPlace> from;  // the previous pose (moved, unchanged, disappeared); absent in old records
  std::optional<FloorPlace> to;    // the new pose (moved, unchanged, appeared, seen); absent in old records
};

struct StageTime {
  std::string stage;       // "register" (when enabled), "propose", "static", "arrange" (with the passes after it), "transfer", "smooth",
                           // "update"
  double seconds = 0.0;
};

struct StepResult {
  // The input scan's points in input order, with class_id and instance_id, in the model's frame (moved by
  // registration.pose when registration.applied; segmentedIn gives the scan's own frame).
  PointCloud segmented;
  registration::Registration registration;  // what registration found (all zero when it was off)
  bool registration_enabled = false;        // registration ran
  points::ColourGain colour_gain;           // the scan's colour gain (not estimated: 1, colours as scanned)
  TemporalModel model;              // M_i: the new arrangement appended, geometry fused, new objects added
  Arrangement arrangement;          // A_i (also model.arrangements.back())
  std::vector<ObjectChange> changes;  // every dynamic object of M_{i-1} or M_i, by uid
  std::vector<StageTime> times;     // in pipeline order
  double seconds = 0.0;
  std::string device;               // "cpu" or the Vulkan device name
  std::size_t static_points = 0;    // scan points found to be static structure
  std::size_t labelled_points = 0;  // scan points with an instance after smoothing
  std::size_t kept_points = 0;      // scan points labelled from the previous scan (unmoved objects, structure)
  transfer::FillResult fill;        // points labelled by the static fill and by growth
  double spacing = 0.0;                                // the scan's median point spacing, metres
  bool normals_estimated = false;                      // the scan had no normals: estimated (points/normals.h)
  std::vector<arrange::StayDecision> stayed;           // placements returned to the previous pose (stay.h)
  std::vector<arrange::RescueDecision> rescued;        // placements replaced by a proposal (rescue.h)
  std::vector<transfer::VanishedObject> vanished;      // placements left out after label fill (vanished.h)
  std::vector<std::int32_t> reidentified;              // lost objects found again in unexplained components
                                                       //   by the model update (reidentify.h), by uid
  std::vector<arrange::LookalikeDecision> reassigned;  // lookalikes given another place or left out
  std::vector<arrange::CarryDecision> carried;         // objects on a moved support (carry.h), applied or not
  std::vector<Placement> moves_refused;                // placements left out: a move on next to no score
                                                       //   (placements.h, requireMoveEvidence)
  bool oracle_static_mask = false;  // true when the ORACLE static mask was used (comparison only)
};

// Throws InvalidArgument for a missing model or scan, a model without arrangements, a previous scan without
// labels; the stages' own errors otherwise (InvalidArgument, GpuError).
StepResult runStep(const StepInput& input, gpu::Context* ctx, const StepParams& params = {});

// The frame segmented scans are written in: the scan's own (its file's coordinates, the default: the
// points exactly as given, with labels) or the model's (moved by the registration).
enum class OutputFrame { kScan, kModel };
std::string_view outputFrameName(OutputFrame frame);  // "scan", "model"

// result.segmented in `frame`: kModel as it is; kScan the step's input `scan` (as given, before
// registration) with the segmentation's labels. InvalidArgument when the sizes differ.
PointCloud segmentedIn(const StepResult& result, const PointCloud& scan, OutputFrame frame);

}  // namespace rescan::pipeline
