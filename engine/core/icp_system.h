#pragma once
// The linear system of one gravity-constrained point-to-plane ICP step (Rescan section 3.3 and 3.6;
// docs/reference.md, "ICP"). Unknowns: floor translation (dx, dz), yaw dtheta about +Y through a pivot, and
// optionally dy. The source is already posed in the target frame; source and target are never centred on
// their own centroids (the reference's defect): the pivot is one point used for both, so the update is a
// single rigid motion. Shared by the CPU reference, the GPU kernel (which accumulates the same 16 numbers
// per workgroup) and geometry fusion.
#include <array>
#include <optional>
#include <string>

#include "engine/core/math.h"

namespace rescan {

// Accumulated normal equations J^T W J x = -J^T W r over correspondences, x = (dx, dz, dtheta, dy).
// Stored as 16 doubles: the upper triangle of the 4x4 matrix (10), the right-hand side (4), the
// correspondence weight sum and the weighted squared residual sum. Merging is addition, so partial sums
// reduced in a fixed order give identical results on any thread count.
struct IcpSystem {
  std::array<double, 16> v{};

  // Adds one correspondence: posed source point p, target point q with unit normal n, weight w > 0.
  // `pivot` is the rotation centre (scan frame, metres), the same for every correspondence of a step.
  void add(const Vec3d& p, const Vec3d& q, const Vec3d& n, const Vec3d& pivot, double w = 1.0);
  void merge(const IcpSystem& o) {
    for (std::size_t i = 0; i < v.size(); ++i) v[i] += o.v[i];
  }
  double weight() const { return v[14]; }
  // Weighted root-mean-square point-to-plane residual, metres (0 without correspondences).
  double rms() const;
  // Index of the (row, col) entry (row <= col) in v; b(i) is at 10 + i.
  static constexpr int at(int r, int c) { return r <= c ? r * 4 - r * (r - 1) / 2 + (c - r) : at(c, r); }
};

struct IcpSolveParams {
  bool solve_y = false;              // include the vertical offset dy
  double min_weight = 6.0;           // fewer (weighted) correspondences than this: degenerate
  double min_eigen_ratio = 1e-4;     // smallest / largest eigenvalue of the scaled system below this: degenerate
  double rotation_scale = 1.0;       // metres per radian used to balance the yaw column (object radius)
  double max_translation = 0.25;     // a step longer than this (metres) is rejected, never taken
  double max_rotation = 0.35;        // a step turning more than this (radians) is rejected
};

struct IcpStep {
  bool ok = false;        // false: degenerate or too large; `delta` is the identity and must not be applied
  std::string reason;     // why it was rejected (empty when ok)
  Pose delta;             // scan-frame update: new pose = delta * old pose
  double rms = 0.0;       // residual before the step, metres
};

// Solves the accumulated system. Never returns a divergent step: degenerate systems (too few
// correspondences, rank loss, e.g. one plane constraining only one direction) and steps beyond the limits
// come back with ok = false.
IcpStep solveIcpStep(const IcpSystem& system, const Vec3d& pivot, const IcpSolveParams& params = {});

}  // namespace rescan
