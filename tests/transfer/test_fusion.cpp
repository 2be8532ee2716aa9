// fuseObject: two partial views of a box fuse into a more complete model (measured surface coverage);
// ICP corrects a small misplacement and refuses what it cannot trust; repeated fusion does not drift.
#include "engine/transfer/fusion.h"

#include <gtest/gtest.h>

#include <cmath>

#include "engine/core/error.h"
#include "engine/core/random.h"
#include "engine/points/grid_index.h"
#include "tests/support/fixtures.h"

namespace rescan::transfer {
namespace {

const Vec3f kMin(-0.3f, 0.f, -0.2f), kMax(0.3f, 0.5f, 0.2f);  // the box, object frame

// The box's faces whose outward normal is in `faces` (+x, -x, +y, -y, +z, -z as 0..5), sampled at
// `spacing` with seeded noise along the normal.
PointCloud view(std::initializer_list<int> faces, float spacing, float noise, std::uint64_t seed) {
  const PointCloud b = fixtures::boxSurface(kMin, kMax, spacing);
  Rng rng(seed);
  PointCloud out;
  for (std::size_t i = 0; i < b.size(); ++i) {
    const Vec3f& n = b.normals[i];
    int f = -1;
    for (int a = 0; a < 3; ++a)
      if (std::abs(n[a]) > 0.5f) f = 2 * a + (n[a] > 0 ? 0 : 1);
    bool keep = false;
    for (const int g : faces) keep = keep || g == f;
    if (!keep) continue;
    out.positions.push_back(b.positions[i] + n * float(rng.normal(0.0, noise)));
    out.normals.push_back(n);
  }
  return out;
}

// Fraction of the true box surface (bottom excluded) within 1.5 cm of the cloud.
double coverage(const PointCloud& cloud) {
  const PointCloud truth = view({0, 1, 2, 4, 5}, 0.01f, 0.f, 0);
  const points::GridIndex idx(cloud.positions, 0.015f);
  points::Neighbor nb;
  std::size_t n = 0;
  for (const auto& q : truth.positions) n += idx.nearest(q, 0.015f, nb) ? 1 : 0;
  return double(n) / double(truth.size());
}

double meanDistanceToBox(const PointCloud& cloud) {
  double s = 0;
  for (const auto& p : cloud.positions) {
    // Distance to the box surface (points are near it, inside or outside).
    const Vec3f d = (p - 0.5f * (kMin + kMax)).cwiseAbs() - 0.5f * (kMax - kMin);
    const float outside = d.cwiseMax(0.f).norm();
    const float inside = std::min(d.maxCoeff(), 0.f);
    s += outside + std::abs(inside);
  }
  return s / double(cloud.size());
}

TEST(FuseObject, TwoPartialViewsOfABoxAreMoreCompleteThanEither) {
  const PointCloud model = view({0, 2, 4, 1}, 0.01f, 0.002f, 1);      // +x, top, +z, -x
  const PointCloud other_obj = view({0, 2, 4, 5}, 0.01f, 0.002f, 2);  // +x, top, +z, -z
  // The second view in the scan: the object stands at `truth`; the arrangement's pose is a little off.
  const Pose truth = Pose::floor(2.0, 1.0, 0.7);
  const Pose placed = Pose::floor(2.02, 0.985, 0.7 + 0.035);
  const PointCloud segment = transformed(other_obj, truth);
  const FusionResult r = fuseObject(model, segment, placed);
  EXPECT_TRUE(r.icp_ok) << r.icp_reason;
  EXPECT_TRUE(r.merged);
  EXPECT_TRUE(r.surface_ok) << r.surface_reason;
  // ICP recovered the true pose.
  EXPECT_LT(r.refined_pose.distanceTo(truth), 0.004);
  EXPECT_LT(r.refined_pose.rotationAngleTo(truth), 0.005);
  EXPECT_GT(r.icp_inliers, 0.5);
  const double c_model = coverage(model), c_other = coverage(other_obj), c_fused = coverage(r.geometry);
  EXPECT_LT(c_model, 0.8);
  EXPECT_LT(c_other, 0.9);
  EXPECT_GT(c_fused, 0.97);
  EXPECT_GT(c_fused, std::max(c_model, c_other) + 0.1);
  // The mean surface is on the box, closer than the noisy input.
  EXPECT_LT(meanDistanceToBox(r.geometry), 0.0015);
  EXPECT_EQ(r.points_before, model.size());
  EXPECT_EQ(r.points_segment, segment.size());
  EXPECT_EQ(r.points_after, r.geometry.size());
  ASSERT_EQ(r.geometry.normals.size(), r.geometry.size());
  // Uniformly resampled: about one point per square centimetre of the 1.24 m^2 surface, far fewer than merged.
  EXPECT_LT(r.geometry.size(), model.size() + segment.size());
  EXPECT_GT(r.geometry.size(), 6000u);
}

// A segment from a scan three times denser than the model's 1 cm spacing is thinned before ICP and the
// merge: the fused model is as complete and as close to the box as from the full segment, ICP finds the
// same pose, and the counts report the segment as given.
TEST(FuseObject, ASegmentFromADenseScanIsThinnedToTheModelsSpacing) {
  const PointCloud model = view({0, 2, 4, 1}, 0.01f, 0.002f, 1);
  const Pose truth = Pose::floor(2.0, 1.0, 0.7);
  const Pose placed = Pose::floor(2.02, 0.985, 0.7 + 0.035);
  const PointCloud segment = transformed(view({0, 2, 4, 5}, 0.0033f, 0.002f, 2), truth);
  FusionParams p;
  const FusionResult full = fuseObject(model, segment, placed, p);
  p.scan_spacing = 0.0033f;
  const FusionResult thin = fuseObject(model, segment, placed, p);
  ASSERT_TRUE(full.icp_ok && thin.icp_ok) << full.icp_reason << " / " << thin.icp_reason;
  EXPECT_TRUE(thin.merged && thin.surface_ok);
  EXPECT_LT(thin.refined_pose.distanceTo(truth), 0.004);
  EXPECT_LT(thin.refined_pose.distanceTo(full.refined_pose), 0.002);
  EXPECT_EQ(thin.points_segment, segment.size());
  EXPECT_NE(thin.geometry.positions, full.geometry.positions);  // fused from the thinned points
  EXPECT_GT(coverage(thin.geometry), 0.97);
  EXPECT_NEAR(coverage(thin.geometry), coverage(full.geometry), 0.01);
  EXPECT_LT(meanDistanceToBox(thin.geometry), 0.0015);
  // A scan no denser than half the model's spacing is fused as given.
  p.scan_spacing = 0.006f;
  const FusionResult as_given = fuseObject(model, segment, placed, p);
  EXPECT_EQ(as_given.geometry.positions, full.geometry.positions);
}

TEST(FuseObject, ColoursOfModelAndSegmentAreKeptGeometryUnchanged) {
  const PointCloud model = view({0, 2, 4, 1}, 0.01f, 0.002f, 1);
  const Pose truth = Pose::floor(2.0, 1.0, 0.7);
  const PointCloud segment = transformed(view({0, 2, 4, 5}, 0.01f, 0.002f, 2), truth);
  PointCloud model_c = model, segment_c = segment;
  model_c.colors.assign(model.size(), Rgb{200, 10, 10});
  segment_c.colors.assign(segment.size(), Rgb{10, 10, 200});
  const FusionResult plain = fuseObject(model, segment, truth);
  const FusionResult coloured = fuseObject(model_c, segment_c, truth);
  ASSERT_TRUE(coloured.merged);
  EXPECT_FALSE(plain.geometry.hasColors());
  EXPECT_EQ(plain.geometry.positions, coloured.geometry.positions);
  EXPECT_EQ(plain.geometry.normals, coloured.geometry.normals);
  ASSERT_EQ(coloured.geometry.colors.size(), coloured.geometry.size());
  std::size_t red = 0, blue = 0;
  for (const Rgb& c : coloured.geometry.colors) {
    red += c == Rgb{200, 10, 10};
    blue += c == Rgb{10, 10, 200};
  }
  EXPECT_EQ(red + blue, coloured.geometry.size());  // every sample one of its sources' colours
  EXPECT_GT(red, 0u);
  EXPECT_GT(blue, 0u);
  // Only one side coloured: no colours (PointCloud concatenate joins an attribute both have).
  EXPECT_FALSE(fuseObject(model, segment_c, truth).geometry.hasColors());
}

TEST(FuseObject, RepeatedFusionNeitherDriftsNorGrows) {
  PointCloud model = view({0, 2, 4, 1}, 0.01f, 0.002f, 3);
  const Pose pose = Pose::floor(-1.0, 0.5, -0.4);
  std::size_t first = 0;
  for (int step = 0; step < 5; ++step) {
    const PointCloud seg = transformed(view({0, 2, 4, 5}, 0.01f, 0.002f, 10 + std::uint64_t(step)), pose);
    const FusionResult r = fuseObject(model, seg, pose);
    ASSERT_FALSE(r.geometry.empty());
    model = r.geometry;
    if (step == 0) first = model.size();
    const Aabb b = boundsOf(model.positions);
    EXPECT_LT((b.min - kMin).cwiseAbs().maxCoeff(), 0.01f) << step;
    EXPECT_LT((b.max - kMax).cwiseAbs().maxCoeff(), 0.01f) << step;
    EXPECT_LT(r.correction.t.norm(), 0.003) << step;
  }
  EXPECT_LT(double(model.size()), 1.1 * double(first));
  EXPECT_GT(double(model.size()), 0.85 * double(first));  // maximal Poisson-disk sets vary by a few per cent
  EXPECT_GT(coverage(model), 0.97);
}

TEST(FuseObject, UntrustworthyIcpIsRefusedAndTheGivenPoseKept) {
  // One plane only (the top face): yaw and floor translation are unconstrained, the step is degenerate.
  PointCloud model = view({2}, 0.01f, 0.f, 4);
  const Pose pose = Pose::floor(0.5, 0.5, 0.0);
  const PointCloud seg = transformed(view({2}, 0.012f, 0.f, 5), Pose::floor(0.53, 0.5, 0.0));
  const FusionResult r = fuseObject(model, seg, pose);
  EXPECT_FALSE(r.icp_ok);
  EXPECT_FALSE(r.icp_reason.empty());
  EXPECT_TRUE(r.correction.isApprox(Pose()));
  EXPECT_TRUE(r.refined_pose.isApprox(pose, 1e-9));
  EXPECT_TRUE(r.merged);
  EXPECT_FALSE(r.geometry.empty());
}

TEST(FuseObject, AWrongSegmentIsNotMergedWhenIcpFails) {
  // A segment 80 cm away from where the pose puts it: no correspondence, ICP refused, nothing merged.
  const PointCloud model = view({0, 2, 4, 1}, 0.01f, 0.f, 8);
  const PointCloud seg = transformed(view({0, 2, 4, 5}, 0.01f, 0.f, 9), Pose::floor(0.8, 0.0, 0.0));
  const FusionResult r = fuseObject(model, seg, Pose());
  EXPECT_FALSE(r.icp_ok);
  EXPECT_FALSE(r.merged);
  EXPECT_LT(r.icp_inliers, 0.2);
  EXPECT_NEAR(coverage(r.geometry), coverage(model), 0.02);
}

TEST(FuseObject, SmallOrMissingSegmentsAndBadInput) {
  const PointCloud model = view({0, 2, 4}, 0.01f, 0.f, 6);
  PointCloud tiny;
  tiny.positions = {Vec3f(0.3f, 0.2f, 0.f)};
  tiny.normals = {Vec3f::UnitX()};
  FusionResult r = fuseObject(model, tiny, Pose());
  EXPECT_FALSE(r.merged);
  EXPECT_GE(double(r.geometry.size()), 0.9 * double(model.size()) * 0.5);  // resampled, never emptied
  EXPECT_GT(coverage(r.geometry), 0.5);
  // A new object: no model, the segment alone (without normals: estimated).
  PointCloud seg = view({0, 2, 4}, 0.01f, 0.f, 7);
  seg.normals.clear();
  r = fuseObject(PointCloud{}, seg, Pose());
  EXPECT_TRUE(r.merged);
  EXPECT_FALSE(r.geometry.empty());
  ASSERT_EQ(r.geometry.normals.size(), r.geometry.size());
  EXPECT_THROW(fuseObject(PointCloud{}, PointCloud{}, Pose()), InvalidArgument);
  PointCloud nan = model;
  nan.positions[2].x() = std::nanf("");
  EXPECT_THROW(fuseObject(nan, seg, Pose()), InvalidArgument);
}

}  // namespace
}  // namespace rescan::transfer
