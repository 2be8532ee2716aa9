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
  // Orientation of the remaining normals: towards `viewpoint` when given (the sensor), otherwise
  // towards the vertical axis through the cloud's bounding-box centre (the room centre).
  std::optional<Vec3f> viewpoint;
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
