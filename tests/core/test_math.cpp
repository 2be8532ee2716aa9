#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "engine/core/error.h"
#include "engine/core/math.h"

using namespace rescan;

TEST(Pose, FloorMotionYawAndTranslation) {
  const Pose p = Pose::floor(1.0, -2.0, 0.5, 0.25);
  EXPECT_NEAR(p.yaw(), 0.5, 1e-12);
  EXPECT_NEAR(p.t.x(), 1.0, 1e-12);
  EXPECT_NEAR(p.t.y(), 0.25, 1e-12);
  EXPECT_NEAR(p.t.z(), -2.0, 1e-12);
  // Yaw > 0 turns +X towards -Z (right-handed about +Y).
  const Vec3f x = p.rotate(Vec3f::UnitX());
  EXPECT_NEAR(x.x(), std::cos(0.5), 1e-6);
  EXPECT_NEAR(x.z(), -std::sin(0.5), 1e-6);
  EXPECT_NEAR(p.rotate(Vec3f::UnitY()).y(), 1.0, 1e-6);  // up stays up
}

TEST(Pose, YawCoversFullCircle) {
  for (double yaw : {-3.0, -1.5, 0.0, 1.0, 3.1}) EXPECT_NEAR(Pose::floor(0, 0, yaw).yaw(), yaw, 1e-12);
  EXPECT_NEAR(std::abs(Pose::floor(0, 0, std::numbers::pi).yaw()), std::numbers::pi, 1e-12);
}

TEST(Pose, ComposeAndInverse) {
  const Pose a = Pose::floor(1, 2, 0.3), b = Pose::floor(-0.5, 0.7, -1.2, 0.1);
  const Vec3f q(0.3f, 0.4f, -0.9f);
  const Vec3f ab = (a * b).apply(q);
  const Vec3f ref = a.apply(b.apply(q));
  EXPECT_LT((ab - ref).norm(), 1e-6f);
  EXPECT_TRUE((a * a.inverse()).isApprox(Pose::identity(), 1e-12));
  EXPECT_NEAR(a.rotationAngleTo(b), 1.5, 1e-9);
  EXPECT_NEAR(a.floorDistanceTo(b), std::hypot(1.5, 1.3), 1e-12);
}

TEST(Pose, FromMatrixRoundTripAndRejectsNonRigid) {
  const Pose a = Pose::floor(1, 2, 0.3, 0.4);
  EXPECT_TRUE(Pose::fromMatrix(a.matrix()).isApprox(a, 1e-15));
  Mat4d scaled = a.matrix();
  scaled.topLeftCorner<3, 3>() *= 1.1;
  EXPECT_THROW(Pose::fromMatrix(scaled), InvalidArgument);
  Mat4d mirrored = Mat4d::Identity();
  mirrored(0, 0) = -1;
  EXPECT_THROW(Pose::fromMatrix(mirrored), InvalidArgument);
  Mat4d nan = Mat4d::Identity();
  nan(0, 3) = std::nan("");
  EXPECT_THROW(Pose::fromMatrix(nan), InvalidArgument);
}

TEST(Pose, ZUpToYUpMapsZToY) {
  const Pose r = zUpToYUp();
  EXPECT_LT((r.apply(Vec3f(0, 0, 1)) - Vec3f(0, 1, 0)).norm(), 1e-6f);
  EXPECT_LT((r.apply(Vec3f(1, 0, 0)) - Vec3f(1, 0, 0)).norm(), 1e-6f);
  EXPECT_NEAR(r.R.determinant(), 1.0, 1e-12);
  EXPECT_LT((r.inverse().apply(r.apply(Vec3f(0.1f, 0.2f, 0.3f))) - Vec3f(0.1f, 0.2f, 0.3f)).norm(), 1e-6f);
}

TEST(Aabb, EmptyAndExtend) {
  Aabb b;
  EXPECT_TRUE(b.empty());
  EXPECT_EQ(b.size(), Vec3f::Zero());
  b.extend(Vec3f(1, 2, 3));
  b.extend(Vec3f(-1, 0, 5));
  EXPECT_FALSE(b.empty());
  EXPECT_EQ(b.min, Vec3f(-1, 0, 3));
  EXPECT_EQ(b.max, Vec3f(1, 2, 5));
  EXPECT_TRUE(b.contains(Vec3f(0, 1, 4)));
  EXPECT_FALSE(b.contains(Vec3f(0, 3, 4)));
}
