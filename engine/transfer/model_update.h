#pragma once
// Model update (Rescan section 3.6; docs/transfer.md): from the segmented scan S_i and its arrangement A_i
// to the model M_i: A_i appended, every placed dynamic object's geometry fused with its scan segment,
// new objects for large connected pieces of the scan that no object explains, and the model completion
// (every object's geometry at its step-i pose, composed into one cloud).
#include <cstdint>
#include <string>
#include <vector>

#include "engine/core/model.h"
#include "engine/transfer/fusion.h"
#include "engine/transfer/reidentify.h"

namespace rescan::transfer {

struct UpdateParams {
  FusionParams fusion{};            // per-object ICP + mean surface (cap: fusion.surface.max_points)
  bool fuse = true;                 // false: geometry kept as it was (arrangement and new objects only)
  bool refine_poses = true;         // the appended placement takes fusion's ICP-refined pose when ICP succeeded
  // An object that stayed (UpdateContext::unmoved_uids) is fused at its kept pose when ICP finds fewer
  // correspondences than fusion.min_merge_inliers asks, from unmoved_min_merge_inliers up, when its segment's
  // mean colour lies within unmoved_merge_colour (RGB in [0, 1]) of its model's: a view of sides its model
  // lacks (a first scan that saw it from one side) has few points on the model, and without this the model
  // never learns them. Another colour means the points at the kept place are something else (an object
  // kept where its place was hardly seen, with another standing there now), which must not enter the
  // model; so does a segment or model without colours. unmoved_min_merge_inliers at or above
  // fusion.min_merge_inliers: off.
  double unmoved_min_merge_inliers = 0.0;
  double unmoved_merge_colour = 0.10;
  bool carry_static = true;         // static objects the arrangement omits are placed at their latest pose
  // New objects: connected components of scan points without an instance (kNoInstance).
  bool detect_new = true;
  float component_radius = 0.04f;   // metres: unlabelled points closer than this are connected
  std::size_t min_new_points = 300; // smaller components are noise, not objects
  float min_new_size = 0.15f;       // metres: the component's largest bounding-box side must reach this
  float max_new_size = 3.0f;        // metres: larger components are unexplained structure, not furniture
  float min_new_height = 0.08f;     // metres: flat components (floor patches) are not objects
  // Components stacked over one another are one object (a table's top over its legs, which a 4 cm radius
  // does not connect): their floor footprints (x-z boxes grown by component_radius) overlap by at least
  // this fraction of the smaller one. 0 or less: no merging. Components under stack_min_points take no part.
  float stack_overlap = 0.5f;
  std::size_t stack_min_points = 20;
  std::size_t max_new_objects = 32; // at most this many per step (largest first)
  // Lasting clutter is not new: a component whose points mostly (at least `persistent_fraction`) lie
  // within `persistent_radius` of points the previous segmented scan left without an instance was there
  // before, unexplained, and stays unlabelled (a real new object stands where the previous scan showed
  // nothing, or something else). Needs the previous segmented scan; off without one.
  bool skip_persistent = true;
  float persistent_radius = 0.05f;  // metres
  double persistent_fraction = 0.5;
  // Class of a new object: the class of the existing dynamic object whose sorted extents (footprint
  // long side, short side, height) are nearest, when that distance is below this; else fallback_class.
  float class_match_tolerance = 0.2f;  // metres
  std::int32_t fallback_class = 39;    // NYU40 otherfurniture
  double new_object_score = 0.4;       // placement score of a new object (the paper's novel-object hysteresis)
  // Before a component becomes a new object, the dynamic objects the arrangement does not place are
  // tried on it (engine/transfer/reidentify.h); one that explains it takes it back (placement score
  // new_object_score: no proposal scored it there).
  // Components from reidentify_min_points up are tried (min_new_points still bounds new objects).
  ReidentifyParams reidentify{};
  std::size_t reidentify_min_points = 100;
  // ... and so are the dynamic objects it places where no scan point is labelled theirs (kept at a place
  // the scan does not show, or placed on nothing): one that explains a piece elsewhere moved there.
  bool reidentify_unexplained = true;
  // ... and so are those it places scoring below this whose model does not explain their own scan points
  // there (fewer than reidentify.min_explained of them within reidentify.match_distance, or their colour
  // more than reidentify.max_colour_difference from the model's): laid on clutter, or on another object of
  // a like shape. One that explains a piece elsewhere moved there; its points at the place it left do not
  // enter its model and stay without an instance. 0: off.
  double reidentify_poor_score = 0.6;
};

struct ObjectFusionStats {
  std::int32_t uid = 0;
  std::size_t points_before = 0;   // model points before
  std::size_t points_segment = 0;  // scan points labelled with this uid
  std::size_t points_after = 0;    // model points after
  bool icp_ok = false;
  bool merged = false;
  bool surface_ok = false;
  bool is_new = false;             // created this step
  double seconds = 0.0;            // wall time of this object's fusion (informational)
  std::string note;                // ICP / surface reason, when any
};

struct UpdateResult {
  TemporalModel model;                     // previous + appended arrangement + fused / new objects
  std::vector<ObjectFusionStats> objects;  // one per fused or created object, in uid order
  std::vector<std::int32_t> new_uids;      // uids created this step, ascending
  std::vector<std::int32_t> reidentified_uids;  // lost objects found again in unexplained components
  std::size_t persistent_components = 0;   // candidate components left unlabelled as lasting clutter
  // The scan's labels with the new objects' points labelled (class and uid); otherwise the input labels.
  std::vector<std::int32_t> class_id;
  std::vector<std::int32_t> instance_id;
};

// `scan`: scan frame, with class_id and instance_id (the final per-point labels, instance = uid or
// kNoInstance); normals used when present. `arrangement`: placements of uids of `previous`, with a step
// greater than every step of previous. Throws InvalidArgument for a scan without labels, inconsistent or
// non-finite input, an instance label that is not a uid of previous, an arrangement placing an unknown
// uid or a uid twice, or a step not after the last one. Pure: no file IO (the caller saves the model).
// Objects absent from the arrangement (removed or unseen) keep their geometry and history.
// What the step knows beyond the scan and its arrangement.
struct UpdateContext {
  const PointCloud* previous_segmented = nullptr;  // S_{i-1} with its instance labels, for skip_persistent
  // Placements at exactly their previous pose (objects that stayed): fused there, the pose never refined,
  // so that pose noise does not accumulate into a move step after step.
  std::vector<std::int32_t> unmoved_uids;
};
UpdateResult updateModel(const TemporalModel& previous, const PointCloud& scan, const Arrangement& arrangement,
                         const UpdateParams& params = {}, const UpdateContext& context = {});

// Model completion: every placed object's geometry at its pose in the arrangement of `step`, concatenated
// in placement order (scan frame; positions, normals when every object has them, class_id = the object's
// class, instance_id = its uid). Throws InvalidArgument when no arrangement has that step.
PointCloud composeModel(const TemporalModel& model, std::int32_t step);

}  // namespace rescan::transfer
