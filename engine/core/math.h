#pragma once
// Linear-algebra aliases, axis-aligned boxes and rigid poses.
// Conventions (docs/stages.md, "Conventions"): metres, +Y up, floor near y = 0; objects move on the floor
// (x, z) and turn about +Y (yaw, radians, right-handed: yaw > 0 turns +X towards -Z).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <limits>
#include <span>

namespace rescan {

using Vec3f = Eigen::Vector3f;
using Vec3d = Eigen::Vector3d;
using Mat3d = Eigen::Matrix3d;
using Mat4d = Eigen::Matrix4d;
using Rgb = std::array<std::uint8_t, 3>;

// Axis-aligned bounding box. Empty (min > max) until a point is added.
struct Aabb {
  Vec3f min = Vec3f::Constant(std::numeric_limits<float>::infinity());
  Vec3f max = Vec3f::Constant(-std::numeric_limits<float>::infinity());

  bool empty() const { return (min.array() > max.array()).any(); }
  void extend(const Vec3f& p) {
    min = min.cwiseMin(p);
    max = max.cwiseMax(p);
  }
  void extend(const Aabb& b) {
    if (b.empty()) return;
    extend(b.min);
    extend(b.max);
  }
  Vec3f size() const { return empty() ? Vec3f::Zero() : Vec3f(max - min); }
  Vec3f center() const { return empty() ? Vec3f::Zero() : Vec3f(0.5f * (min + max)); }
  bool contains(const Vec3f& p) const { return (p.array() >= min.array()).all() && (p.array() <= max.array()).all(); }
};

Aabb boundsOf(std::span<const Vec3f> points);
// The mean x and z of points (their centroid on the floor plane: x, z), summed in double; zero for none.
Eigen::Vector2d floorCentroid(std::span<const Vec3f> points);

// Rigid transform x -> R x + t (object frame -> scan frame for placements). R is orthonormal with det +1.
struct Pose {
  Mat3d R = Mat3d::Identity();
  Vec3d t = Vec3d::Zero();

  static Pose identity() { return {}; }
  // Floor-plane motion: rotation by `yaw` radians about +Y, then translation (x, y, z).
  static Pose floor(double x, double z, double yaw, double y = 0.0);
  static Pose translation(const Vec3d& t);
  // From a 4x4 matrix; throws InvalidArgument when it is not rigid within `tolerance`
  // (orthonormality, det +1, last row 0 0 0 1) or holds a non-finite value.
  static Pose fromMatrix(const Mat4d& m, double tolerance = 1e-5);

  Mat4d matrix() const;
  Pose inverse() const;
  Pose operator*(const Pose& o) const { return {R * o.R, R * o.t + t}; }  // (this * o)(x) = this(o(x))

  Vec3f apply(const Vec3f& p) const { return (R * p.cast<double>() + t).cast<float>(); }
  Vec3f rotate(const Vec3f& n) const { return (R * n.cast<double>()).cast<float>(); }

  // Yaw of the rotation about +Y in (-pi, pi] (the heading of the rotated +X axis projected on the floor).
  double yaw() const;
  // Angle of the relative rotation R^T R' in radians, in [0, pi].
  double rotationAngleTo(const Pose& o) const;
  // Distance between translations in metres (3D, and on the floor plane x-z only).
  double distanceTo(const Pose& o) const { return (t - o.t).norm(); }
  double floorDistanceTo(const Pose& o) const { return Eigen::Vector2d(t.x() - o.t.x(), t.z() - o.t.z()).norm(); }
  bool operator==(const Pose& o) const { return R == o.R && t == o.t; }  // exact
  bool isApprox(const Pose& o, double tol = 1e-9) const {
    return (R - o.R).cwiseAbs().maxCoeff() <= tol && (t - o.t).cwiseAbs().maxCoeff() <= tol;
  }
};

// Rotate Z-up input (ScanNet, 3RScan) into this engine's Y-up frame: (x, y, z) -> (x, z, -y).
// A proper rotation (-90 degrees about +X); zUpToYUp().inverse() maps back.
Pose zUpToYUp();

}  // namespace rescan
