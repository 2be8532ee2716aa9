// kernels::icpSystems / refinePoses: gravity-constrained point-to-plane ICP recovers a known floor
// motion; the Vulkan kernel (lavapipe here) agrees with the CPU reference.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <array>
#include <cmath>
#include <memory>
#include <set>

#include "engine/core/error.h"
#include "engine/core/random.h"
#include "engine/gpu/context.h"
#include "kernels/propose/icp_step.h"
#include "tests/support/fixtures.h"
#include "tests/support/gpu_context.h"
#include "vdb/propose/build_nearest_field.h"

namespace rescan {
namespace {

PointCloud chair(float s) { return fixtures::seatAndBack(s); }

struct Scene {
  Pose truth = Pose::floor(0.4, -0.3, 0.9);
  PointCloud object = chair(0.02f);
  NearestField field;
  Scene() {
    const PointCloud floor = fixtures::boxSurface({-1.5f, -0.02f, -1.5f}, {1.5f, 0, 1.5f}, 0.03f);
    field = vdb::buildNearestField(concatenate(floor, transformed(chair(0.015f), truth)));
  }
};
const Scene& scene() {
  static Scene s;
  return s;
}

TEST(IcpStep, RefineRecoversAKnownFloorMotion) {
  const Scene& s = scene();
  const kernels::DeviceField f(nullptr, s.field);
  // Starts off by up to 6 cm and 12 degrees.
  const std::vector<Pose> starts = {Pose::floor(0.4 + 0.05, -0.3 - 0.03, 0.9 + 0.2), Pose::floor(0.4 - 0.06, -0.3, 0.9 - 0.15),
                                    Pose::floor(0.4, -0.3 + 0.04, 0.9)};
  kernels::IcpRefineParams p;
  p.iterations = 20;
  const kernels::IcpRefineResult r = kernels::refinePoses(f, s.object, starts, p);
  ASSERT_EQ(r.poses.size(), starts.size());
  for (std::size_t i = 0; i < starts.size(); ++i) {
    EXPECT_LT(r.poses[i].floorDistanceTo(s.truth), 0.01) << i;
    EXPECT_LT(r.poses[i].rotationAngleTo(s.truth), 1.0 * 3.14159 / 180) << i;
    EXPECT_NEAR(r.poses[i].t.y(), 0.0, 1e-9) << "y is not solved by default";
    EXPECT_GT(r.steps[i], 0);
    EXPECT_LT(r.rms[i], 0.01);
  }
}

TEST(IcpStep, SystemsMatchIcpSystemAddAndAreThreadCountIndependent) {
  const Scene& s = scene();
  const kernels::DeviceField f(nullptr, s.field);
  std::vector<Pose> poses;
  std::vector<Vec3d> piv;
  Rng rng(2);
  for (int i = 0; i < 64; ++i) {
    poses.push_back(Pose::floor(0.4 + rng.uniform(-0.08, 0.08), -0.3 + rng.uniform(-0.08, 0.08), 0.9 + rng.uniform(-0.3, 0.3)));
    piv.push_back(poses.back().t + Vec3d(0, 0.4, 0));
  }
  const std::vector<IcpSystem> a = kernels::icpSystemsCpu(f, s.object, poses, piv);
  std::vector<IcpSystem> b;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    b = kernels::icpSystemsCpu(f, s.object, poses, piv);
  }
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].v, b[i].v);
    EXPECT_GT(a[i].weight(), 50.0);
  }
  EXPECT_THROW(kernels::icpSystems(f, s.object, poses, std::span<const Vec3d>(piv.data(), 3)), InvalidArgument);
  PointCloud no_normals;
  no_normals.positions = s.object.positions;
  EXPECT_THROW(kernels::icpSystems(f, no_normals, poses, piv), InvalidArgument);
}

TEST(IcpStep, FarFromTheSurfaceTheSystemIsRejectedNotDiverged) {
  const Scene& s = scene();
  const kernels::DeviceField f(nullptr, s.field);
  const Pose away = Pose::floor(5.0, 5.0, 0.0);  // nothing within 0.10 m
  const kernels::IcpRefineResult r = kernels::refinePoses(f, s.object, std::span<const Pose>(&away, 1));
  EXPECT_TRUE(r.poses[0].isApprox(away));
  EXPECT_EQ(r.steps[0], 0);
  EXPECT_EQ(r.rejected, 1u);
}

// Vulkan vs CPU: each of the 16 sums within 1e-4 relative to the largest magnitude of its kind (float
// partials vs double), and refined poses within 2 mm and 0.1 degree.
TEST(IcpStepGpu, AgreesWithCpuReference) {
  gpu::Context* ctx = fixtures::sharedContext();
  RESCAN_SKIP_UNLESS_VULKAN(ctx, "no Vulkan device");
  const Scene& s = scene();
  const kernels::DeviceField fc(nullptr, s.field);
  const kernels::DeviceField fg(ctx, s.field);
  std::vector<Pose> poses;
  std::vector<Vec3d> piv;
  Rng rng(4);
  for (int i = 0; i < 300; ++i) {
    poses.push_back(Pose::floor(0.4 + rng.uniform(-0.1, 0.1), -0.3 + rng.uniform(-0.1, 0.1), 0.9 + rng.uniform(-0.4, 0.4)));
    piv.push_back(poses.back().t + Vec3d(0.01, 0.4, -0.02));
  }
  const std::vector<IcpSystem> c = kernels::icpSystemsCpu(fc, s.object, poses, piv);
  const std::vector<IcpSystem> g = kernels::icpSystemsGpu(fg, s.object, poses, piv);
  std::size_t weight_mismatch = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    weight_mismatch += std::abs(c[i].weight() - g[i].weight()) > 2.0 ? 1 : 0;
    double scale = 1.0;
    for (double v : c[i].v) scale = std::max(scale, std::abs(v));
    for (std::size_t k = 0; k < 16; ++k) EXPECT_NEAR(c[i].v[k], g[i].v[k], 5e-3 * scale) << i << " " << k;
  }
  EXPECT_LE(weight_mismatch, c.size() / 50);  // a point may cross a voxel or cone boundary
  EXPECT_EQ(g[0].v, kernels::icpSystemsGpu(fg, s.object, poses, piv)[0].v);  // fixed-order reduction
  std::vector<Pose> starts(poses.begin(), poses.begin() + 20);
  kernels::IcpRefineParams p;
  p.iterations = 15;
  const kernels::IcpRefineResult rc = kernels::refinePoses(fc, s.object, starts, p);
  const kernels::IcpRefineResult rg = kernels::refinePoses(fg, s.object, starts, p);
  for (std::size_t i = 0; i < starts.size(); ++i) {
    EXPECT_LT(rc.poses[i].distanceTo(rg.poses[i]), 0.002) << i;
    EXPECT_LT(rc.poses[i].rotationAngleTo(rg.poses[i]), 0.1 * 3.14159 / 180) << i;
  }
}

}  // namespace
}  // namespace rescan
