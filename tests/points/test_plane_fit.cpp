// fitPlane: the plane of a tilted, noisy patch, its side from the normals, and the degenerate cases.
#include <gtest/gtest.h>

#include <cmath>

#include "engine/points/plane_fit.h"

namespace rescan::points {
namespace {

TEST(PlaneFit, FindsATiltedPlaneItsSideAndItsSpread) {
  // The plane through (0, 1, 0) with normal (0, 0.6, 0.8); points alternately 1 cm in front and behind.
  const Vec3f n(0.f, 0.6f, 0.8f), u(1.f, 0.f, 0.f), v(0.f, 0.8f, -0.6f), c(0.f, 1.f, 0.f);
  std::vector<Vec3f> pts, normals;
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 20; ++j) {
      const float off = (i + j) % 2 ? 0.01f : -0.01f;
      pts.push_back(c + 0.05f * float(i) * u + 0.05f * float(j) * v + off * n);
      normals.push_back(-n);  // the normals face the other side
    }
  const auto fit = fitPlane(pts, normals);
  ASSERT_TRUE(fit);
  EXPECT_NEAR(fit->normal.dot(-n.cast<double>()), 1.0, 1e-6);
  EXPECT_NEAR(fit->rms, 0.01, 1e-5);
  EXPECT_NEAR(fit->signedDistance(c), 0.0, 1e-5);
  EXPECT_NEAR(fit->signedDistance(c - 0.1f * n), 0.1, 1e-5);  // in front: the side the normals face
  EXPECT_TRUE(fit->box.contains(pts.front()));
  EXPECT_TRUE(fit->box.contains(pts.back()));
  // Without normals the plane is the same up to its side.
  const auto bare = fitPlane(pts);
  ASSERT_TRUE(bare);
  EXPECT_NEAR(std::abs(bare->normal.dot(n.cast<double>())), 1.0, 1e-6);
}

TEST(PlaneFit, EmptyOrNonFiniteGivesNone) {
  EXPECT_FALSE(fitPlane({}));
  const std::vector<Vec3f> bad = {{0.f, 0.f, 0.f}, {1.f, 0.f, 0.f}, {0.f, NAN, 1.f}};
  EXPECT_FALSE(fitPlane(bad));
}

}  // namespace
}  // namespace rescan::points
