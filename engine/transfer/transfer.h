#pragma once
// Segmentation transfer (Rescan section 3.5; docs/transfer.md): every placed object's geometry at its pose
// in the scan; each scan point copies the labels of the nearest posed object point within a radius
// (5 cm, 7.5 cm for static structure) whose normal is within 70 degrees of its own; the rest stay
// unlabelled (class 0, instance kNoInstance).
#include <cstdint>
#include <span>
#include <vector>

#include "engine/core/model.h"

namespace rescan::transfer {

struct TransferParams {
  float max_dist = 0.05f;          // metres: search radius for dynamic objects
  float static_max_dist = 0.075f;  // metres: search radius for static structure (model.isStatic)
  float max_normal_angle = 1.2217305f;  // radians (70 degrees); ignored where the scan or the object has no normals
  // Static objects of the model that the arrangement does not place are carried over at their latest
  // pose in model.arrangements (identity when never placed): static structure is carried, not searched,
  // so an arrangement of dynamic objects alone still labels walls and floor.
  bool carry_static = true;
  // Static fill: each planar static object (a plane fits its posed points with an RMS residual below
  // static_fill_max_rms: a wall, the floor) also claims the points still unlabelled after the pass above
  // that lie on its plane (within static_fill_plane_dist, normals within static_fill_normal_angle) inside
  // its bounds grown by static_fill_margin. Walls and floor revealed where furniture used to stand, or
  // seen for the first time, are static structure too and labelled like the static objects (docs/reference.md,
  // "Labels of unmoved objects"). Nearest plane wins; margin 0: off.
  float static_fill_margin = 0.5f;            // metres
  float static_fill_plane_dist = 0.03f;       // metres
  float static_fill_normal_angle = 0.5235988f;  // radians (30 degrees)
  float static_fill_max_rms = 0.02f;          // metres
  std::size_t static_fill_min_points = 100;   // smaller static objects are not treated as planes
};

struct TransferResult {
  std::vector<std::int32_t> class_id;     // per scan point, NYU40 id, 0 = unlabelled
  std::vector<std::int32_t> instance_id;  // per scan point, object uid, kNoInstance = unlabelled
  std::vector<float> distance;            // per scan point, metres to the source point (infinity when unlabelled)
  // Per scan point, in [0.5, 1]: 1 - 0.5 * distance / radius for labelled points, 1 for unlabelled ones;
  // the data-term weight for smoothLabels (a label from far away is easier to overturn).
  std::vector<float> confidence;
  std::size_t labelled = 0;               // points with an instance
  std::size_t labelled_static = 0;        // of which from static objects
  std::size_t static_filled = 0;          // of which by the static fill (confidence 0.5)
};

// The placements actually transferred: the arrangement's, plus carried-over static objects (see
// TransferParams::carry_static), in uid order. Throws InvalidArgument for a uid the model lacks.
std::vector<Placement> effectivePlacements(const TemporalModel& model, const Arrangement& arrangement, bool carry_static);

// Scan in scan frame (positions; normals used when present). Throws InvalidArgument for an empty or
// inconsistent scan, a non-finite scan point, a placement of an unknown uid, a uid placed twice, or bad
// parameters (non-positive or non-finite radii, angle outside [0, pi]). Deterministic on any thread count.
// Ties between a static and a dynamic source at the same distance go to the dynamic object; ties within
// one kind go to the lower posed-point index (objects in uid order).
TransferResult transferLabels(const PointCloud& scan, const TemporalModel& model, const Arrangement& arrangement,
                              const TransferParams& params = {});

// The class of each instance label: model.find(uid)->class_id, 0 for kNoInstance. Throws InvalidArgument
// for an unknown uid. Used after smoothing, which works on instance labels only.
std::vector<std::int32_t> classesOf(const TemporalModel& model, std::span<const std::int32_t> instance_ids);

}  // namespace rescan::transfer
