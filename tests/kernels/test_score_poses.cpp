// kernels::scorePoses: the Vulkan kernel (lavapipe here) against the CPU reference, and the score's
// analytic properties (the formula of kernels/propose/score_poses.h).
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <array>
#include <cmath>
#include <set>
#include <memory>
#include <numbers>

#include "engine/core/error.h"
#include "engine/core/random.h"
#include "engine/gpu/context.h"
#include "kernels/propose/score_poses.h"
#include "tests/support/fixtures.h"
#include "tests/support/gpu_context.h"
#include "vdb/propose/build_nearest_field.h"

namespace rescan {
namespace {

PointCloud chair(float s) { return fixtures::seatAndBack(s); }
PointCloud room(float s) {
  PointCloud r = fixtures::boxSurface({-1.5f, -0.02f, -1.5f}, {1.5f, 0, 1.5f}, s);
  r = concatenate(r, fixtures::boxSurface({-1.52f, 0, -1.5f}, {-1.5f, 1.2f, 1.5f}, s));
  r = concatenate(r, fixtures::boxSurface({-1.5f, 0, -1.52f}, {1.5f, 1.2f, -1.5f}, s));
  return r;
}

struct Scene {
  PointCloud object;  // object frame
  PointCloud scan;
  NearestField field;
};
Scene makeScene(const Pose& at) {
  Scene s;
  s.object = chair(0.02f);
  s.scan = concatenate(room(0.03f), transformed(chair(0.015f), at));
  s.field = vdb::buildNearestField(s.scan);
  return s;
}

std::vector<Pose> randomPoses(std::size_t n, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<Pose> out;
  for (std::size_t i = 0; i < n; ++i)
    out.push_back(Pose::floor(rng.uniform(-0.6, 0.9), rng.uniform(-0.6, 0.9), rng.uniform(-3.2, 3.2), rng.uniform(-0.05, 0.05)));
  return out;
}

TEST(ScorePoses, ObjectAtItsOwnPoseScoresNearOne) {
  const Pose at = Pose::floor(0.3, 0.4, 0.7);
  const Scene s = makeScene(at);
  const kernels::DeviceField f(nullptr, s.field);
  const std::vector<Pose> poses = {at, Pose::floor(0.3 + 0.5, 0.4, 0.7), Pose::floor(0.3, 0.4, 0.7 + 1.2)};
  const std::vector<double> sc = kernels::scorePosesCpu(f, s.object, poses);
  ASSERT_EQ(sc.size(), 3u);
  EXPECT_GT(sc[0], 0.93);
  EXPECT_LE(sc[0], 1.0);
  EXPECT_LT(sc[1], sc[0] - 0.3);
  EXPECT_LT(sc[2], sc[0] - 0.2);
  kernels::ScoreParams plane;
  plane.variant = kernels::ScoreVariant::kPointToPlane;
  const std::vector<double> sp = kernels::scorePosesCpu(f, s.object, poses, plane);
  EXPECT_GE(sp[0], sc[0] - 1e-6);  // |n.(p-q)| <= |p-q|
  EXPECT_GT(sp[0], 0.95);
}

TEST(ScorePoses, ScoreMatchesTheFormulaForOnePoint) {
  // Scan: one point with normal +Y; object: one point with normal +Y tilted by 20 degrees, 3 cm above.
  PointCloud scan;
  scan.positions = {Vec3f(0, 0, 0)};
  scan.normals = {Vec3f(0, 1, 0)};
  const NearestField nf = vdb::buildNearestField(scan);
  const kernels::DeviceField f(nullptr, nf);
  const float th = 20.0f * std::numbers::pi_v<float> / 180.0f;
  PointCloud obj;
  obj.positions = {Vec3f(0.0f, 0.03f, 0.0f)};
  obj.normals = {Vec3f(std::sin(th), std::cos(th), 0)};
  const Pose id;
  const double expect = 0.05 * std::exp(-th * th / (2 * 0.25)) + 0.95 * std::exp(-0.03 * 0.03 / (2 * 0.01));
  EXPECT_NEAR(kernels::scorePosesCpu(f, obj, std::span<const Pose>(&id, 1))[0], expect, 2e-5);
  // Beyond the normal cone (40 degrees) or the distance (0.12 m): 0.
  const float t2 = 40.0f * std::numbers::pi_v<float> / 180.0f;
  obj.normals = {Vec3f(std::sin(t2), std::cos(t2), 0)};
  EXPECT_EQ(kernels::scorePosesCpu(f, obj, std::span<const Pose>(&id, 1))[0], 0.0);
  // A flipped normal counts as the same line by default, and as 180 degrees off when signed.
  obj.normals = {Vec3f(-std::sin(th), -std::cos(th), 0)};
  EXPECT_NEAR(kernels::scorePosesCpu(f, obj, std::span<const Pose>(&id, 1))[0], expect, 2e-5);
  kernels::ScoreParams signed_normals;
  signed_normals.unsigned_normals = false;
  EXPECT_EQ(kernels::scorePosesCpu(f, obj, std::span<const Pose>(&id, 1), signed_normals)[0], 0.0);
  obj.normals = {Vec3f(0, 1, 0)};
  obj.positions = {Vec3f(0, 0.12f, 0)};
  EXPECT_EQ(kernels::scorePosesCpu(f, obj, std::span<const Pose>(&id, 1))[0], 0.0);
}

TEST(ScorePoses, CpuIsIdenticalOnAnyThreadCount) {
  const Scene s = makeScene(Pose::floor(0.2, -0.1, 2.0));
  const kernels::DeviceField f(nullptr, s.field);
  const std::vector<Pose> poses = randomPoses(400, 5);
  const std::vector<double> a = kernels::scorePosesCpu(f, s.object, poses);
  std::vector<double> b;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    b = kernels::scorePosesCpu(f, s.object, poses);
  }
  EXPECT_EQ(a, b);
}

TEST(ScorePoses, BadInputThrows) {
  const Scene s = makeScene(Pose());
  const kernels::DeviceField f(nullptr, s.field);
  PointCloud no_normals;
  no_normals.positions = s.object.positions;
  const Pose id;
  EXPECT_THROW(kernels::scorePoses(f, no_normals, std::span<const Pose>(&id, 1)), InvalidArgument);
  Pose nan;
  nan.t.x() = std::nan("");
  EXPECT_THROW(kernels::scorePoses(f, s.object, std::span<const Pose>(&nan, 1)), InvalidArgument);
  PointCloud big = fixtures::randomCloud(70000, 1);
  EXPECT_THROW(kernels::scorePoses(f, big, std::span<const Pose>(&id, 1)), InvalidArgument);
  EXPECT_EQ(kernels::scorePoses(f, PointCloud{}, std::span<const Pose>(&id, 1)), std::vector<double>{0.0});
}

// Vulkan against the CPU reference on random poses and clouds. Tolerance: per pose |gpu - cpu| <= 0.01
// (float rounding can move a point across a voxel or threshold boundary: one point of ~500 changes a
// score by at most 0.002), mean difference <= 1e-4.
TEST(ScorePosesGpu, AgreesWithCpuReferenceOnRandomPosesAndClouds) {
  gpu::Context* ctx = fixtures::sharedContext();
  RESCAN_SKIP_UNLESS_VULKAN(ctx, "no Vulkan device");
  for (const auto variant : {kernels::ScoreVariant::kPointDistance, kernels::ScoreVariant::kPointToPlane}) {
    for (std::uint64_t seed = 1; seed <= 2; ++seed) {
      Rng rng(seed);
      const Pose at = Pose::floor(rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-3, 3));
      Scene s;
      s.object = chair(0.02f);
      // The scene plus a random cloud: points with random normals across the room.
      PointCloud noise = fixtures::randomCloud(400, seed, -1.5f, 1.5f);
      noise.colors.clear();
      noise.radius.clear();
      noise.class_id.clear();
      noise.instance_id.clear();
      s.field = vdb::buildNearestField(concatenate(concatenate(room(0.03f), transformed(chair(0.015f), at)), noise));
      const kernels::DeviceField fc(nullptr, s.field);
      const kernels::DeviceField fg(ctx, s.field);
      std::vector<Pose> poses = randomPoses(1500, seed + 10);
      poses.push_back(at);
      kernels::ScoreParams p;
      p.variant = variant;
      const std::vector<double> c = kernels::scorePosesCpu(fc, s.object, poses, p);
      const std::vector<double> g = kernels::scorePosesGpu(fg, s.object, poses, p);
      ASSERT_EQ(c.size(), g.size());
      double sum = 0.0, worst = 0.0;
      for (std::size_t i = 0; i < c.size(); ++i) {
        const double d = std::abs(c[i] - g[i]);
        sum += d;
        worst = std::max(worst, d);
      }
      EXPECT_LE(worst, 0.01) << "seed " << seed;
      EXPECT_LE(sum / static_cast<double>(c.size()), 1e-4) << "seed " << seed;
      EXPECT_GT(g.back(), 0.9);
      // Same answers on a second run (fixed-point sums: order-independent).
      EXPECT_EQ(g, kernels::scorePosesGpu(fg, s.object, poses, p));
      // Dispatch through the common entry point.
      EXPECT_EQ(kernels::scorePoses(fg, s.object, poses, p), g);
    }
  }
}

TEST(ScorePosesGpu, ManyPosesUseTwoDimensionalDispatch) {
  gpu::Context* ctx = fixtures::sharedContext();
  RESCAN_SKIP_UNLESS_VULKAN(ctx, "no Vulkan device");
  const Pose at = Pose::floor(0.1, 0.2, 0.3);
  const Scene s = makeScene(at);
  const kernels::DeviceField fc(nullptr, s.field);
  const kernels::DeviceField fg(ctx, s.field);
  PointCloud small = subset(s.object, std::vector<std::uint32_t>{0, 50, 100, 150, 200, 250});
  std::vector<Pose> poses = randomPoses(70000, 9);
  poses.back() = at;
  const std::vector<double> c = kernels::scorePosesCpu(fc, small, poses);
  const std::vector<double> g = kernels::scorePosesGpu(fg, small, poses);
  std::size_t differ = 0;
  for (std::size_t i = 0; i < c.size(); ++i) differ += std::abs(c[i] - g[i]) > 1e-4 ? 1 : 0;
  EXPECT_LE(differ, c.size() / 200);
  EXPECT_GT(g.back(), 0.8);
}

// The kernels read block 0, leaf 0 and scan point 0 of every lookup and discard them on a miss, so an
// empty field must still have them on the device (kernels/propose/device_field.cpp).
TEST(ScorePosesGpu, EmptyFieldScoresZero) {
  gpu::Context* ctx = fixtures::sharedContext();
  RESCAN_SKIP_UNLESS_VULKAN(ctx, "no Vulkan device");
  const NearestField empty;
  const kernels::DeviceField fg(ctx, empty);
  const Scene s = makeScene(Pose::floor(0.1, 0.2, 0.3));
  const std::vector<Pose> poses = randomPoses(100, 3);
  EXPECT_EQ(kernels::scorePosesGpu(fg, s.object, poses), std::vector<double>(poses.size(), 0.0));
}

}  // namespace
}  // namespace rescan
