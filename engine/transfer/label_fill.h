#pragma once
// Filling the gaps transfer leaves (docs/transfer.md, "Label fill"): scan points no posed object explains
// within the transfer radius although they belong to something known.
//   static fill: a point the static-structure pass found to be floor, wall or ceiling takes the label of the
//     nearest point labelled with a static object, within `static_radius`.
//   growth: a connected piece of unlabelled, non-static points that touches exactly one placed dynamic object
//     (or static furniture: see grow_static_min_extent)
//     and lies mostly inside its posed bounding box (grown by `grow_margin`, and by `grow_below` downwards),
//     or that with the object's posed model is no larger than the largest model of its class, takes its label.
//   skin: a piece no object takes that touches a planar static object (a wall, the floor) and scatters about its
//     plane, part of it behind the plane where nothing can stand, is noise on that surface and takes its label.
// Deterministic: every decision reads the labels as they were before the pass.
#include <cstdint>
#include <span>
#include <vector>

#include "engine/core/model.h"
#include "engine/core/point_cloud.h"

namespace rescan::transfer {

struct FillParams {
  bool static_fill = true;
  float static_radius = 0.30f;      // metres: farthest static label a static point may take
  bool grow = true;
  float grow_link = 0.03f;          // metres: unlabelled points closer than this form one piece, and a piece
                                    // touches an object when one of its points is this close to the object's
  float grow_margin = 0.15f;        // metres added to every side of the object's posed bounding box
  float grow_below = 0.50f;         // metres added below the box's bottom too (gravity: the legs and base a model,
                                    // cut from an earlier view that hid them, lacks hang below what it holds)
  float grow_inside = 0.9f;         // fraction of the piece's points that must lie in that box
  // Or, for an object whose model lacks what the scan shows of it now (a chair first seen from its back):
  // the piece with the object's posed model is no larger than the largest model of the object's class
  // (yaw-invariant extents, transfer/reidentify.h: footprint long and short side, height; each + this).
  // 0 or less: the box test only.
  float grow_class_slack = 0.10f;   // metres
  std::size_t grow_max_points = 50000;  // larger pieces are left alone (not a missing part of one object)
  // A static object grows too when every side of its model's bounds reaches this (a cabinet or a
  // bookshelf, whose far side a new viewpoint shows; a wall, the floor, a picture or a window on a wall is
  // thinner, and the static fill covers planes). 0: static objects never grow.
  float grow_static_min_extent = 0.10f;  // metres
  // Skin: depth noise of a wall or the floor (at range, at grazing angles) scatters a few centimetres to both
  // sides of the surface, beyond the static-structure pass's inlier band and the transfer radius. A piece
  // that touches a planar static object (its points labelled in this scan, at least skin_min_points of
  // them, fit a plane within skin_max_rms), lies at least grow_inside of it within skin_depth of that plane
  // and inside its points' bounds grown by grow_margin, and at least skin_behind of it behind the plane,
  // takes its label. An object standing against a wall or on the floor lies in front of it.
  bool skin = true;
  float skin_depth = 0.10f;           // metres from the plane, either side
  float skin_behind = 0.25f;          // fraction of the piece's points behind the plane
  float skin_max_rms = 0.02f;         // metres
  std::size_t skin_min_points = 100;  // labelled points of the object in this scan
};

struct FillResult {
  std::size_t static_filled = 0;    // points labelled by the static fill
  std::size_t grown = 0;            // points labelled by growth
  std::size_t pieces_grown = 0;
  std::size_t skin = 0;             // points labelled as a planar static object's surface noise
};

// `instance`: per scan point uid or kNoInstance, updated in place. `is_static`: per scan point (empty: no
// static fill). Placements of `arrangement` must be uids of `model`. Throws InvalidArgument for mismatched
// sizes or bad parameters.
FillResult fillLabels(const PointCloud& scan, std::span<const std::uint8_t> is_static, const TemporalModel& model,
                      const Arrangement& arrangement, std::vector<std::int32_t>& instance, const FillParams& params = {});

}  // namespace rescan::transfer
