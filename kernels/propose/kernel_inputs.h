#pragma once
// Internal to kernels/: argument checks and conversion of core types to the shared SSBO layouts.
#include <cmath>
#include <numbers>
#include <span>
#include <string>
#include <vector>

#include "engine/core/error.h"
#include "engine/core/math.h"
#include "engine/core/point_cloud.h"
#include "shaders/shared/nearest_field_layout.h"

namespace rescan::kernels::detail {

inline void checkObject(const char* fn, const PointCloud& object, std::size_t max_points) {
  object.validate(std::string(fn) + ": object");
  if (!object.empty() && !object.hasNormals()) throw InvalidArgument(std::string(fn) + ": the object needs normals");
  if (object.size() > max_points)
    throw InvalidArgument(std::string(fn) + ": " + std::to_string(object.size()) + " object points, at most " +
                          std::to_string(max_points));
  for (std::size_t i = 0; i < object.size(); ++i)
    if (!object.positions[i].allFinite() || !object.normals[i].allFinite())
      throw InvalidArgument(std::string(fn) + ": non-finite object point or normal at " + std::to_string(i));
}

inline void checkPoses(const char* fn, std::span<const Pose> poses) {
  for (std::size_t i = 0; i < poses.size(); ++i)
    if (!poses[i].R.allFinite() || !poses[i].t.allFinite())
      throw InvalidArgument(std::string(fn) + ": non-finite pose at " + std::to_string(i));
}

// Float rows of [R | t] as both implementations use them.
struct PoseF {
  float r[3][4];
  Vec3f apply(const Vec3f& p) const {
    return Vec3f(r[0][0] * p.x() + r[0][1] * p.y() + r[0][2] * p.z() + r[0][3],
                 r[1][0] * p.x() + r[1][1] * p.y() + r[1][2] * p.z() + r[1][3],
                 r[2][0] * p.x() + r[2][1] * p.y() + r[2][2] * p.z() + r[2][3]);
  }
  Vec3f rotate(const Vec3f& p) const {
    return Vec3f(r[0][0] * p.x() + r[0][1] * p.y() + r[0][2] * p.z(), r[1][0] * p.x() + r[1][1] * p.y() + r[1][2] * p.z(),
                 r[2][0] * p.x() + r[2][1] * p.y() + r[2][2] * p.z());
  }
};
inline PoseF toPoseF(const Pose& pose) {
  PoseF f{};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) f.r[i][j] = static_cast<float>(pose.R(i, j));
    f.r[i][3] = static_cast<float>(pose.t(i));
  }
  return f;
}
inline shaders::PoseRows toPoseRows(const Pose& pose, const Vec3d& pivot = Vec3d::Zero()) {
  const PoseF f = toPoseF(pose);
  shaders::PoseRows r{};
  r.r0 = {f.r[0][0], f.r[0][1], f.r[0][2], f.r[0][3]};
  r.r1 = {f.r[1][0], f.r[1][1], f.r[1][2], f.r[1][3]};
  r.r2 = {f.r[2][0], f.r[2][1], f.r[2][2], f.r[2][3]};
  r.pivot = {static_cast<float>(pivot.x()), static_cast<float>(pivot.y()), static_cast<float>(pivot.z()), 0.f};
  return r;
}
inline std::vector<shaders::PointNormal> toPointNormals(const PointCloud& c) {
  std::vector<shaders::PointNormal> out(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Vec3f& p = c.positions[i];
    const Vec3f& n = c.normals[i];
    out[i] = {{p.x(), p.y(), p.z(), 0.f}, {n.x(), n.y(), n.z(), 0.f}};
  }
  return out;
}

// Arguments of icpSystems (both implementations): `object` as checkObject, poses as checkPoses, one pivot
// per pose.
inline void checkIcpInputs(const PointCloud& object, std::span<const Pose> poses, std::span<const Vec3d> pivots,
                           std::size_t max_points) {
  checkObject("icpSystems", object, max_points);
  checkPoses("icpSystems", poses);
  if (pivots.size() != poses.size())
    throw InvalidArgument("icpSystems: " + std::to_string(pivots.size()) + " pivots for " + std::to_string(poses.size()) +
                          " poses");
}

// cos of an angle in degrees, in float as both implementations compare it.
inline float cosDegrees(float degrees) { return std::cos(degrees * std::numbers::pi_v<float> / 180.0f); }

}  // namespace rescan::kernels::detail
