// fitPlane (see plane_fit.h).
#include "engine/points/plane_fit.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace rescan::points {

std::optional<FittedPlane> fitPlane(std::span<const Vec3f> positions, std::span<const Vec3f> normals) {
  if (positions.empty()) return std::nullopt;
  const double count = static_cast<double>(positions.size());
  Vec3d c = Vec3d::Zero();
  for (const Vec3f& p : positions) c += p.cast<double>();
  c /= count;
  Mat3d cov = Mat3d::Zero();
  for (const Vec3f& p : positions) {
    const Vec3d d = p.cast<double>() - c;
    cov += d * d.transpose();
  }
  cov /= count;
  Vec3d nsum = Vec3d::Zero();
  for (std::size_t i = 0; i < normals.size() && i < positions.size(); ++i) nsum += normals[i].cast<double>();
  const Eigen::SelfAdjointEigenSolver<Mat3d> eig(cov);
  FittedPlane out;
  out.normal = eig.eigenvectors().col(0).normalized();
  if (!out.normal.allFinite()) return std::nullopt;
  if (out.normal.dot(nsum) < 0.0) out.normal = -out.normal;
  out.offset = out.normal.dot(c);
  out.rms = std::sqrt(std::max(0.0, eig.eigenvalues()(0)));
  for (const Vec3f& p : positions) out.box.extend(p);
  return out;
}

}  // namespace rescan::points
