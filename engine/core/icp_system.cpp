// Gravity-constrained point-to-plane ICP step (see icp_system.h). Linearisation about the identity of
// p' = R_y(dtheta) (p - c) + c + (dx, dy, dz): d p'/d dtheta = ((p - c).z, 0, -(p - c).x), so the Jacobian
// row of the residual n . (p' - q) is (n.x, n.z, n.x (p-c).z - n.z (p-c).x, n.y).
#include "engine/core/icp_system.h"

#include <Eigen/Eigenvalues>
#include <cmath>

namespace rescan {

void IcpSystem::add(const Vec3d& p, const Vec3d& q, const Vec3d& n, const Vec3d& pivot, double w) {
  const Vec3d d = p - pivot;
  const double j[4] = {n.x(), n.z(), n.x() * d.z() - n.z() * d.x(), n.y()};
  const double r = n.dot(p - q);
  for (int a = 0; a < 4; ++a) {
    for (int b = a; b < 4; ++b) v[at(a, b)] += w * j[a] * j[b];
    v[10 + a] -= w * j[a] * r;
  }
  v[14] += w;
  v[15] += w * r * r;
}

double IcpSystem::rms() const { return v[14] > 0.0 ? std::sqrt(v[15] / v[14]) : 0.0; }

IcpStep solveIcpStep(const IcpSystem& s, const Vec3d& pivot, const IcpSolveParams& params) {
  IcpStep out;
  out.rms = s.rms();
  if (!(s.weight() >= params.min_weight)) {
    out.reason = "too few correspondences";
    return out;
  }
  const int n = params.solve_y ? 4 : 3;
  // Scale the yaw unknown to metres so the eigenvalue test compares like with like.
  const double scale[4] = {1.0, 1.0, params.rotation_scale > 0.0 ? 1.0 / params.rotation_scale : 1.0, 1.0};
  Eigen::Matrix4d A = Eigen::Matrix4d::Zero();
  Eigen::Vector4d b = Eigen::Vector4d::Zero();
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n; ++c) A(r, c) = s.v[IcpSystem::at(r, c)] * scale[r] * scale[c];
    b(r) = s.v[10 + r] * scale[r];
  }
  const Eigen::MatrixXd An = A.topLeftCorner(n, n);
  if (!An.allFinite() || !b.allFinite()) {
    out.reason = "non-finite system";
    return out;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(An);
  const Eigen::VectorXd ev = eig.eigenvalues();  // ascending
  if (!(ev(n - 1) > 0.0) || !(ev(0) >= params.min_eigen_ratio * ev(n - 1))) {
    out.reason = "degenerate system (rank-deficient constraints)";
    return out;
  }
  const Eigen::VectorXd y = eig.eigenvectors() * (ev.cwiseInverse().asDiagonal() *
                                                  (eig.eigenvectors().transpose() * b.head(n)));
  double x[4] = {0, 0, 0, 0};
  for (int i = 0; i < n; ++i) x[i] = y(i) * scale[i];
  const double step_t = std::sqrt(x[0] * x[0] + x[1] * x[1] + x[3] * x[3]);
  if (!std::isfinite(step_t) || !std::isfinite(x[2])) {
    out.reason = "non-finite step";
    return out;
  }
  if (step_t > params.max_translation || std::abs(x[2]) > params.max_rotation) {
    out.reason = "step beyond the limits";
    return out;
  }
  // delta(p) = R (p - c) + c + t  =  R p + (c - R c + t)
  const Pose rot = Pose::floor(0.0, 0.0, x[2]);
  out.delta.R = rot.R;
  out.delta.t = pivot - rot.R * pivot + Vec3d(x[0], x[3], x[1]);
  out.ok = true;
  return out;
}

}  // namespace rescan
