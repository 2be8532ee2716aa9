#pragma once
// Re-identification of lost objects (docs/transfer.md, "New objects"): a connected piece of the scan that no
// placed object explains is matched against the model's dynamic objects that the step does not place (moved
// out of sight of the proposals, left out, or found vanished), or places where its model does not explain
// what the scan shows (UpdateParams), before it may become a new object. The pose
// search runs the other way round from the proposals: it asks how much of the piece the object's model
// explains, not how much of the model the scan shows, so a sofa seen from one side (a fifth of its model)
// is found as well as a fully seen one.
#include <cstdint>
#include <functional>
#include <optional>
#include <span>

#include "engine/core/model.h"
#include "engine/core/point_cloud.h"

namespace rescan::transfer {

struct ReidentifyParams {
  bool enabled = true;
  float match_distance = 0.03f;       // metres: a piece point this close to the posed model is explained
  double min_explained = 0.70;        // fraction of the piece's points the model must explain
  // ... or at least `min_explained_whole` of them, when `min_on_piece` of the model's points lie on the piece
  // at that pose and min_explained of the piece stands within the model's footprint (its bounding box on
  // the floor, grown by extent_slack): the model saw fewer sides of the object than this scan shows (a box
  // seen from above before, now from the side too). min_on_piece above 1: off.
  double min_explained_whole = 0.40;
  double min_on_piece = 0.80;
  float extent_slack = 0.10f;         // metres: the piece's long side may exceed the model's footprint
                                      //   diagonal, and its height the model's, by this (a view is a part
                                      //   of the object)
  // Colour (RGB in [0, 1], Euclidean; no test without colours on both): the mean colour of the piece's
  // explained points against that of the model points nearest them, at the found pose. A mean over the
  // explained part only, because a piece holds what the scan shows next to the object too (the top of the
  // desk under a monitor), and a model's mean over all its points is that of the sides it was seen from.
  double max_colour_difference = 0.15;
  // Cheap reject before the search: the whole piece's mean colour against the whole model's.
  double prefilter_colour_difference = 0.25;
  int yaw_steps = 24;                 // coarse yaws over 360 degrees
  float grid_step = 0.10f;            // metres: coarse translations over the model's footprint
  std::size_t search_points = 100;    // piece points (strided) scored in the coarse search
  std::size_t refine_poses = 4;       // best coarse poses refined locally
};

struct Reidentified {
  std::int32_t uid = 0;
  Pose pose;                // the object's pose in the scan (object frame -> scan)
  double explained = 0.0;   // fraction of the piece's points within match_distance of the posed model
};

// How well an object's model at a pose explains a piece of the scan, as reidentifyPiece measures it.
struct PieceFit {
  double explained = 0.0;              // fraction of the piece's points within match_distance of the posed model
  std::optional<double> colour_off;    // mean colour of those points against the model points nearest them
                                       //   (RGB in [0, 1], Euclidean); none without colours on both, or none explained
};

// `object`'s geometry at `pose` (object -> scan) against `piece` (scan frame). Only match_distance is read.
// Throws InvalidArgument for match_distance <= 0.
PieceFit explainsAt(const ObjectModel& object, const PointCloud& piece, const Pose& pose, const ReidentifyParams& params = {});

// Mean colour of a cloud, RGB in [0, 1]; nothing without colours.
std::optional<Eigen::Vector3d> meanColour(const PointCloud& c);

// Yaw-invariant extents of points: the footprint's sides along its principal axes (long, short) and the
// height, metres. A rectangle's principal axes are its sides, so a turned copy measures the same.
Vec3f yawInvariantExtents(std::span<const Vec3f> pts);

// The candidate (uids of `model`'s dynamic objects with geometry) whose model best explains `piece` (scan
// points, scan frame), when one explains at least min_explained of it; ties by the lower uid. The object's
// height is that of its latest placement. Deterministic. Throws InvalidArgument for an unknown uid.
// `admit` (optional) is asked about a candidate that passes the cheap gates (extents, overall colour), before
// its pose search; one it refuses is skipped (a costlier test of candidacy, made only where it can matter).
std::optional<Reidentified> reidentifyPiece(const TemporalModel& model, std::span<const std::int32_t> candidates,
                                            const PointCloud& piece, const ReidentifyParams& params = {},
                                            const std::function<bool(std::int32_t)>& admit = {});

}  // namespace rescan::transfer
