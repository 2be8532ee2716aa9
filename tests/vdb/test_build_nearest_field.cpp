// vdb::buildNearestField against brute force on analytic boxes.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <limits>

#include "engine/core/error.h"
#include "engine/core/nearest_field.h"
#include "engine/core/random.h"
#include "tests/support/fixtures.h"
#include "vdb/propose/build_nearest_field.h"

namespace rescan {
namespace {

PointCloud scene() {
  PointCloud a = fixtures::boxSurface({0, 0, 0}, {1.0f, 0.5f, 0.8f}, 0.03f);
  PointCloud b = fixtures::boxSurface({1.3f, 0.1f, -0.2f}, {1.6f, 0.9f, 0.3f}, 0.025f);
  return concatenate(a, b);
}

float bruteNearest2(const PointCloud& c, const Vec3f& q, std::int32_t* index) {
  float best = std::numeric_limits<float>::infinity();
  *index = -1;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const float dx = c.positions[i].x() - q.x(), dy = c.positions[i].y() - q.y(), dz = c.positions[i].z() - q.z();
    const float d = dx * dx + dy * dy + dz * dz;
    if (d < best) {
      best = d;
      *index = static_cast<std::int32_t>(i);
    }
  }
  return best;
}

class NearestFieldVoxel : public ::testing::TestWithParam<float> {};

// Every voxel centre of a random sample in a box around `scan` holds the point nearest to it when that point
// is within the band, and nothing when none is.
void expectExact(const PointCloud& scan, float voxel, const Vec3f& shift) {
  vdb::NearestFieldParams p;
  p.voxel = voxel;
  vdb::NearestFieldStats st;
  const NearestField f = vdb::buildNearestField(scan, p, &st);
  EXPECT_NO_THROW(f.validate());
  EXPECT_GT(st.active_voxels, 1000u);
  EXPECT_EQ(st.leaves, f.leafCount());
  Rng rng(3);
  int inside_band = 0;
  for (int t = 0; t < 3000; ++t) {
    // A random voxel centre in a box around the scene.
    const Vec3f q = shift + Vec3f(static_cast<float>(rng.uniform(-0.3, 1.9)), static_cast<float>(rng.uniform(-0.3, 1.2)),
                                  static_cast<float>(rng.uniform(-0.5, 1.1)));
    const Vec3f g = (q - f.origin) / f.voxel;
    const Vec3f c = f.origin + (Vec3f(std::floor(g.x()), std::floor(g.y()), std::floor(g.z())) + Vec3f::Constant(0.5f)) * f.voxel;
    std::int32_t bi = -1;
    const float d2 = bruteNearest2(scan, c, &bi);
    const std::int32_t got = f.lookup(c);
    if (d2 <= p.band * p.band * 0.98f) {
      ++inside_band;
      ASSERT_GE(got, 0) << "voxel centre within the band has no point";
      // The nearest point itself, or one as near (a tie).
      EXPECT_LE((scan.positions[static_cast<std::size_t>(got)] - c).squaredNorm(), d2 * (1.0f + 1e-5f) + 1e-9f);
    } else if (d2 > p.band * p.band * 1.02f) {
      EXPECT_EQ(got, -1) << "voxel centre beyond the band holds a point";
    }
  }
  EXPECT_GT(inside_band, 300);
}

TEST_P(NearestFieldVoxel, VoxelCentresGetTheirNearestPointWithinTheBand) {
  expectExact(scene(), GetParam(), Vec3f::Zero());
  // Far from the origin, at negative coordinates too (leaf coordinates below zero).
  const Vec3f shift(-3.31f, -0.73f, -12.9f);
  PointCloud moved = scene();
  for (Vec3f& q : moved.positions) q += shift;
  expectExact(moved, GetParam(), shift);
}
// 0.014: the finest voxel for the default 10 cm band (the band reaches 7.5 voxels, one leaf).
INSTANTIATE_TEST_SUITE_P(Voxels, NearestFieldVoxel, ::testing::Values(0.014f, 0.02f, 0.025f, 0.03f, 0.05f));

TEST(NearestField, LookupOfAnyPointFindsAScanPointNearby) {
  const PointCloud scan = scene();
  const NearestField f = vdb::buildNearestField(scan);
  for (std::size_t i = 0; i < scan.size(); i += 7) {
    const Vec3f q = scan.positions[i] + Vec3f(0.01f, -0.005f, 0.007f);
    const std::int32_t got = f.lookup(q);
    ASSERT_GE(got, 0);
    // Stored: nearest to the voxel centre, which is within half a diagonal of q.
    EXPECT_LT((scan.positions[static_cast<std::size_t>(got)] - q).norm(), 0.0125f + 1.7321f * f.voxel);
  }
  EXPECT_EQ(f.lookup(Vec3f(50, 50, 50)), -1);
  EXPECT_EQ(f.lookup(Vec3f(-50, 0, 0)), -1);
  EXPECT_EQ(f.lookup(Vec3f(std::nanf(""), 0, 0)), -1);
}

TEST(NearestField, DeterministicOnAnyThreadCount) {
  const PointCloud scan = scene();
  const NearestField a = vdb::buildNearestField(scan);
  NearestField b;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    b = vdb::buildNearestField(scan);
  }
  EXPECT_EQ(a.block_table, b.block_table);
  EXPECT_EQ(a.leaf_voxels, b.leaf_voxels);
  EXPECT_EQ(a.dims, b.dims);
}

TEST(NearestField, BadInputThrowsAndEmptyScanGivesEmptyField) {
  PointCloud scan = scene();
  PointCloud no_normals;
  no_normals.positions = scan.positions;
  EXPECT_THROW(vdb::buildNearestField(no_normals), InvalidArgument);
  vdb::NearestFieldParams bad;
  bad.voxel = 0.0f;
  EXPECT_THROW(vdb::buildNearestField(scan, bad), InvalidArgument);
  bad = {};
  bad.band = -1.0f;
  EXPECT_THROW(vdb::buildNearestField(scan, bad), InvalidArgument);
  bad = {};
  bad.voxel = 0.01f;  // the 10 cm band would reach beyond the neighbour leaves
  EXPECT_THROW(vdb::buildNearestField(scan, bad), InvalidArgument);
  scan.positions[5].x() = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(vdb::buildNearestField(scan), InvalidArgument);
  const NearestField e = vdb::buildNearestField(PointCloud{});
  EXPECT_TRUE(e.empty());
  EXPECT_EQ(e.lookup(Vec3f::Zero()), -1);
  NearestField broken = vdb::buildNearestField(scene());
  broken.leaf_voxels[0] = static_cast<std::int32_t>(broken.points.size());
  EXPECT_THROW(broken.validate(), InvalidArgument);
}

}  // namespace
}  // namespace rescan
