#include "engine/core/math.h"

#include <cmath>
#include <sstream>

#include "engine/core/error.h"

namespace rescan {

Aabb boundsOf(std::span<const Vec3f> points) {
  Aabb b;
  for (const auto& p : points) b.extend(p);
  return b;
}

Eigen::Vector2d floorCentroid(std::span<const Vec3f> points) {
  if (points.empty()) return Eigen::Vector2d::Zero();
  double cx = 0, cz = 0;
  for (const auto& p : points) {
    cx += p.x();
    cz += p.z();
  }
  return {cx / double(points.size()), cz / double(points.size())};
}

Pose Pose::floor(double x, double z, double yaw, double y) {
  Pose p;
  p.R = Eigen::AngleAxisd(yaw, Vec3d::UnitY()).toRotationMatrix();
  p.t = Vec3d(x, y, z);
  return p;
}

Pose Pose::translation(const Vec3d& t) {
  Pose p;
  p.t = t;
  return p;
}

Pose Pose::fromMatrix(const Mat4d& m, double tolerance) {
  if (!m.allFinite()) throw InvalidArgument("Pose::fromMatrix: matrix has a non-finite entry");
  Mat3d R = m.topLeftCorner<3, 3>();
  const double orth = (R.transpose() * R - Mat3d::Identity()).cwiseAbs().maxCoeff();
  const double det = R.determinant();
  const double row = (m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff();
  if (orth > tolerance || std::abs(det - 1.0) > tolerance || row > tolerance) {
    std::ostringstream os;
    os << "Pose::fromMatrix: not a rigid transform (|R^T R - I| = " << orth << ", det = " << det
       << ", last row off by " << row << ")";
    throw InvalidArgument(os.str());
  }
  Pose p;
  p.R = R;
  p.t = m.topRightCorner<3, 1>();
  return p;
}

Mat4d Pose::matrix() const {
  Mat4d m = Mat4d::Identity();
  m.topLeftCorner<3, 3>() = R;
  m.topRightCorner<3, 1>() = t;
  return m;
}

Pose Pose::inverse() const { return {R.transpose(), -(R.transpose() * t)}; }

double Pose::yaw() const {
  const Vec3d x = R.col(0);
  // Rotation by yaw about +Y maps +X to (cos yaw, 0, -sin yaw).
  return std::atan2(-x.z(), x.x());
}

double Pose::rotationAngleTo(const Pose& o) const {
  const Mat3d rel = R.transpose() * o.R;
  const double c = std::clamp((rel.trace() - 1.0) * 0.5, -1.0, 1.0);
  return std::acos(c);
}

Pose zUpToYUp() {
  Pose p;
  p.R << 1, 0, 0,  //
      0, 0, 1,     //
      0, -1, 0;
  return p;
}

}  // namespace rescan
