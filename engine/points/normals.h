#pragma once
// Normal estimation for clouds without normals: PCA over nearest neighbours, then consistent orientation.
#include <cstdint>
#include <optional>

#include "engine/core/point_cloud.h"

namespace rescan::points {

struct NormalParams {
  std::size_t k = 16;          // neighbours used for the covariance (including the point itself)
  float max_radius = 0.10f;    // metres: neighbours beyond this are ignored
  float up_cos = 0.8f;         // |n . +Y| above this: a horizontal surface, oriented up (+Y)
  // Orientation of the remaining normals: towards `viewpoint` when given (the sensor). Otherwise towards
  // the open side of the surface (`open_side`): walking along the normal both ways (cells of `open_cell`,
  // up to `open_reach`), the way that runs at least `open_margin` further through free space over the
  // room before it meets an occupied cell (the object's own far side, a wall) or leaves the room (no scan
  // point in the column, or below the floor) -- which counts as no way at all; where neither is clearly
  // more open, towards the vertical axis through the cloud's bounding-box centre (the room centre). In a
  // labelled cloud (instance ids, a segmented first scan) the walk against the point's own object comes
  // first: the side that runs two cells further before meeting the object's own far side.
  std::optional<Vec3f> viewpoint;
  bool open_side = true;
  float open_cell = 0.05f;     // metres: the occupancy cells the walk along the normal tests
  float open_reach = 1.20f;    // metres: how far it walks (from 2 cells off the surface)
  float open_margin = 0.60f;   // metres: one side is the open one when it walks this much further
};

struct NormalResult {
  std::size_t estimated = 0;   // points that got a PCA normal
  std::size_t fallback = 0;    // points with fewer than 3 neighbours (or all at one spot): given +Y
};

// Sets cloud.normals (unit length, finite) for every point; existing normals are replaced.
// Deterministic on any thread count. Throws InvalidArgument for k < 3, a non-positive max_radius,
// up_cos outside [0, 1], a non-finite viewpoint or coordinate, or inconsistent attribute sizes.
NormalResult estimateNormals(PointCloud& cloud, const NormalParams& params = {});

}  // namespace rescan::points
