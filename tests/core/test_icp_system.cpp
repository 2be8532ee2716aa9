// The shared gravity-constrained point-to-plane ICP step: exact recovery of a small floor motion from a
// corner of three planes, rejection of degenerate and oversized steps, and order-independent merging.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "engine/core/icp_system.h"

namespace rescan {
namespace {

struct Corr {
  Vec3d q, n;
};

// Points on the floor (y = 0) and on two walls x = 0 and z = 0 of a 1 m corner, with their normals.
std::vector<Corr> corner() {
  std::vector<Corr> out;
  for (int i = 1; i < 10; ++i)
    for (int j = 1; j < 10; ++j) {
      const double a = 0.1 * i, b = 0.1 * j;
      out.push_back({{a, 0.0, b}, {0, 1, 0}});
      out.push_back({{0.0, a, b}, {1, 0, 0}});
      out.push_back({{a, b, 0.0}, {0, 0, 1}});
    }
  return out;
}

// One Gauss-Newton loop: p = current * truth^-1 * q, corresponding to q exactly.
Pose iterate(const Pose& truth, Pose current, int steps, IcpSolveParams params = {}) {
  const auto corr = corner();
  for (int it = 0; it < steps; ++it) {
    IcpSystem s;
    const Vec3d pivot(0.5, 0.5, 0.5);
    for (const auto& c : corr) {
      const Vec3d src = truth.inverse().R * c.q + truth.inverse().t;  // object frame
      const Vec3d p = current.R * src + current.t;
      s.add(p, c.q, c.n, pivot);
    }
    const IcpStep step = solveIcpStep(s, pivot, params);
    EXPECT_TRUE(step.ok) << step.reason;
    if (!step.ok) break;
    current = step.delta * current;
  }
  return current;
}

TEST(IcpSystem, RecoversFloorMotionFromCorner) {
  const Pose truth = Pose::identity();
  const Pose start = Pose::floor(0.04, -0.03, 0.05);
  const Pose got = iterate(truth, start, 6);
  EXPECT_LT(got.distanceTo(truth), 1e-6);
  EXPECT_LT(got.rotationAngleTo(truth), 1e-6);
}

TEST(IcpSystem, SolvesHeightOnlyWhenAsked) {
  const Pose start = Pose::floor(0.02, 0.01, 0.0, 0.03);
  IcpSolveParams with_y;
  with_y.solve_y = true;
  EXPECT_LT(iterate(Pose::identity(), start, 5, with_y).distanceTo(Pose::identity()), 1e-6);
  const Pose no_y = iterate(Pose::identity(), start, 5);
  EXPECT_NEAR(no_y.t.y(), 0.03, 1e-9);  // y untouched
  EXPECT_LT(std::abs(no_y.t.x()) + std::abs(no_y.t.z()), 1e-6);
}

TEST(IcpSystem, SinglePlaneIsDegenerate) {
  IcpSystem s;
  const Vec3d pivot(0, 0, 0);
  for (int i = 0; i < 50; ++i) s.add({0.01 * i, 0.0, 0.1 + 0.01 * i}, {0.01 * i, 0.0, 0.02 * i}, {1, 0, 0}, pivot);
  const IcpStep step = solveIcpStep(s, pivot);
  EXPECT_FALSE(step.ok);
  EXPECT_NE(step.reason.find("degenerate"), std::string::npos);
  EXPECT_TRUE(step.delta.isApprox(Pose::identity()));
}

TEST(IcpSystem, TooFewOrTooLargeIsRejected) {
  IcpSystem empty;
  EXPECT_FALSE(solveIcpStep(empty, Vec3d::Zero()).ok);
  // A 1 m offset would need a step far beyond max_translation.
  IcpSystem s;
  const Vec3d pivot(0.5, 0.5, 0.5);
  for (const auto& c : corner()) s.add(c.q + Vec3d(1.0, 0.0, 1.0), c.q, c.n, pivot);
  const IcpStep step = solveIcpStep(s, pivot);
  EXPECT_FALSE(step.ok);
  EXPECT_NE(step.reason.find("limits"), std::string::npos);
}

TEST(IcpSystem, MergeEqualsSequentialAdd) {
  IcpSystem all, a, b;
  const Vec3d pivot(0.1, 0.2, 0.3);
  const auto corr = corner();
  for (std::size_t i = 0; i < corr.size(); ++i) {
    const Vec3d p = corr[i].q + Vec3d(0.01, 0.0, -0.02);
    all.add(p, corr[i].q, corr[i].n, pivot);
    (i % 2 ? a : b).add(p, corr[i].q, corr[i].n, pivot);
  }
  a.merge(b);
  for (std::size_t i = 0; i < all.v.size(); ++i) EXPECT_NEAR(all.v[i], a.v[i], 1e-12);
  EXPECT_NEAR(all.rms(), a.rms(), 1e-12);
}

}  // namespace
}  // namespace rescan
