#pragma once
// Least-squares plane of a set of points (PCA: the normal is the direction of least variance), with the
// side the points' normals face. Shared by the transfer's static fill and label fill's skin (docs/transfer.md).
#include <optional>
#include <span>

#include "engine/core/math.h"

namespace rescan::points {

struct FittedPlane {
  Vec3d normal = Vec3d::UnitY();  // unit; towards the side the given normals face (their sum), if any
  double offset = 0.0;            // normal . x for the points x of the plane
  double rms = 0.0;               // metres: root mean square distance of the points from the plane
  Aabb box;                       // bounds of the points

  double signedDistance(const Vec3f& p) const { return normal.dot(p.cast<double>()) - offset; }
};

// `normals`: empty, or one per position. Nullopt for an empty set or a degenerate fit (non-finite).
std::optional<FittedPlane> fitPlane(std::span<const Vec3f> positions, std::span<const Vec3f> normals = {});

}  // namespace rescan::points
