// VoxelSet and pairwiseOverlaps (vdb/arrange/occupancy.h) against closed forms on box fixtures.
#include "vdb/arrange/occupancy.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "engine/core/error.h"
#include "engine/core/random.h"
#include "tests/support/fixtures.h"

namespace rescan::vdb {
namespace {

constexpr float kVoxel = 0.05f;

// A unit-volume cube's surface, [0.01, 0.99]^3 (0.98 m: exactly 20 voxels of 5 cm per axis).
PointCloud unitCube() { return fixtures::boxSurface({0.01f, 0.01f, 0.01f}, {0.99f, 0.99f, 0.99f}, 0.02f); }

TEST(VoxelKey, PackUnpackRoundTripsAndOrdersColumns) {
  for (const VoxelCoord c : {VoxelCoord{0, 0, 0}, VoxelCoord{-5, 7, -1}, VoxelCoord{1000000, -1000000, 3}}) {
    EXPECT_EQ(unpackVoxel(packVoxel(c)), c);
  }
  // Same (x, z) column, ascending y: consecutive keys.
  EXPECT_EQ(packVoxel({3, 5, 2}) + 1, packVoxel({3, 6, 2}));
  EXPECT_LT(packVoxel({3, 100, 2}), packVoxel({3, -100, 3}));
}

TEST(VoxelSet, SurfaceVoxelsOfAPointSet) {
  const std::vector<Vec3f> pts = {{0.01f, 0.01f, 0.01f}, {0.02f, 0.03f, 0.04f}, {0.06f, 0.f, 0.f}, {-0.01f, 0.f, 0.f}};
  const VoxelSet s = VoxelSet::fromPoints(pts, kVoxel);
  EXPECT_EQ(s.count(), 3u);  // the first two share voxel (0,0,0)
  EXPECT_TRUE(s.contains({0.04f, 0.04f, 0.04f}));
  EXPECT_TRUE(s.contains({-0.04f, 0.01f, 0.01f}));
  EXPECT_FALSE(s.contains({0.11f, 0.f, 0.f}));
  EXPECT_NEAR(s.volume(), 3 * 0.05 * 0.05 * 0.05, 1e-9);  // the voxel size is a float
  const auto centers = s.centers();
  ASSERT_EQ(centers.size(), 3u);
  for (const auto& c : centers) EXPECT_TRUE(s.contains(c));
}

TEST(VoxelSet, CubeSurfaceAndSolidCounts) {
  const PointCloud cube = unitCube();
  const VoxelSet surface = VoxelSet::fromPoints(cube.positions, kVoxel);
  const VoxelSet solid = VoxelSet::solidFromPoints(cube.positions, kVoxel);
  EXPECT_EQ(surface.count(), 8000u - 18u * 18u * 18u);  // the shell of a 20^3 block
  EXPECT_EQ(solid.count(), 8000u);
  EXPECT_NEAR(solid.volume(), 1.0, 1e-6);
  EXPECT_TRUE(solid.contains({0.5f, 0.5f, 0.5f}));
  EXPECT_FALSE(surface.contains({0.5f, 0.5f, 0.5f}));
}

TEST(VoxelSet, TwoUnitCubesOverlappingByHalf) {
  const PointCloud cube = unitCube();
  const VoxelSet a = VoxelSet::solidFromPoints(cube.positions, kVoxel);
  const VoxelSet b = VoxelSet::solidFromPoints(cube.positions, kVoxel, Pose::translation({0.5, 0.0, 0.0}));
  const double overlap = static_cast<double>(a.intersectionCount(b)) * kVoxel * kVoxel * kVoxel;
  EXPECT_NEAR(overlap, 0.5, 1.0 * 1.0 * kVoxel);  // within one voxel layer of the 1 m^2 contact face
  EXPECT_EQ(a.intersectionCount(b), b.intersectionCount(a));
  EXPECT_EQ(a.unionCount(b), a.count() + b.count() - a.intersectionCount(b));
  const VoxelSet d = a.minus(b);
  EXPECT_EQ(d.count(), a.count() - a.intersectionCount(b));
  EXPECT_EQ(d.intersectionCount(b), 0u);
  // Offset by a quarter voxel: still half within a layer.
  const VoxelSet c = VoxelSet::solidFromPoints(cube.positions, kVoxel, Pose::translation({0.5125, 0.0, 0.0}));
  EXPECT_NEAR(static_cast<double>(a.intersectionCount(c)) * kVoxel * kVoxel * kVoxel, 0.5, kVoxel);
}

TEST(VoxelSet, RotationAboutUpKeepsTheSolidVolume) {
  const PointCloud cube = fixtures::boxSurface({-0.49f, 0.01f, -0.49f}, {0.49f, 0.99f, 0.49f}, 0.02f);
  const VoxelSet a = VoxelSet::solidFromPoints(cube.positions, kVoxel);
  const VoxelSet r = VoxelSet::solidFromPoints(cube.positions, kVoxel, Pose::floor(0.0, 0.0, 3.14159265358979 / 2));
  EXPECT_EQ(a.count(), r.count());
  const VoxelSet q = VoxelSet::solidFromPoints(cube.positions, kVoxel, Pose::floor(0.0, 0.0, 3.14159265358979 / 4));
  EXPECT_NEAR(q.volume(), 0.98 * 0.98 * 0.98, 0.15);  // a turned cube: same volume within its voxelised rim
}

TEST(VoxelSet, ColumnFillLeavesTheSpaceUnderATableTopEmpty) {
  PointCloud table = fixtures::boxSurface({0.f, 0.70f, 0.f}, {1.f, 0.74f, 0.6f}, 0.02f);  // top
  for (const float x : {0.f, 0.96f})
    for (const float z : {0.f, 0.56f})
      table = concatenate(table, fixtures::boxSurface({x, 0.f, z}, {x + 0.04f, 0.70f, z + 0.04f}, 0.02f));  // legs
  const VoxelSet solid = VoxelSet::solidFromPoints(table.positions, kVoxel);
  EXPECT_FALSE(solid.contains({0.5f, 0.3f, 0.3f}));  // under the top
  EXPECT_TRUE(solid.contains({0.5f, 0.72f, 0.3f}));  // the top
  EXPECT_TRUE(solid.contains({0.02f, 0.3f, 0.02f})); // a leg
}

TEST(VoxelSet, DilationAndIndices) {
  const VoxelSet one = VoxelSet::fromPoints(std::vector<Vec3f>{{0.01f, 0.01f, 0.01f}}, kVoxel);
  EXPECT_EQ(one.dilated(0).count(), 1u);
  EXPECT_EQ(one.dilated(1).count(), 27u);
  EXPECT_EQ(one.dilated(2).count(), 125u);
  const VoxelSet base = one.dilated(1);
  const VoxelSet probe = VoxelSet::fromPoints(std::vector<Vec3f>{{0.01f, 0.01f, 0.01f}, {0.5f, 0.5f, 0.5f}}, kVoxel);
  const auto idx = probe.indicesIn(base);
  ASSERT_EQ(idx.size(), 1u);
  EXPECT_EQ(base.keys()[idx[0]], one.keys()[0]);
  EXPECT_EQ(base.indicesIn(base).size(), base.count());
  const std::vector<Vec3f> probe_pts = {{0.01f, 0.01f, 0.01f}, {0.5f, 0.5f, 0.5f}};
  EXPECT_EQ(base.ranksOfPoints(probe_pts), idx);
  EXPECT_EQ(base.ranksOfPoints(probe_pts, Pose::translation({0.05, 0.0, 0.0})).size(), 1u);  // (1,0,0) is in base
  EXPECT_TRUE(base.ranksOfPoints(probe_pts, Pose::translation({0.5, 0.0, 0.0})).empty());
}

TEST(VoxelSet, ErosionRemovesTheOuterLayer) {
  const VoxelSet solid = VoxelSet::solidFromPoints(unitCube().positions, kVoxel);
  EXPECT_EQ(solid.eroded(0).count(), 8000u);
  EXPECT_EQ(solid.eroded(1).count(), 18u * 18u * 18u);
  EXPECT_EQ(solid.eroded(2).count(), 16u * 16u * 16u);
  const PointCloud sheet = fixtures::boxSurface({0.01f, 0.01f, 0.01f}, {0.99f, 0.01f, 0.99f}, 0.02f);
  EXPECT_EQ(VoxelSet::solidFromPoints(sheet.positions, kVoxel).eroded(1).count(), 0u);
  EXPECT_THROW(static_cast<void>(solid.eroded(-1)), InvalidArgument);
}

TEST(VoxelSet, ErosionKeepsExactlyTheVoxelsWhoseSixFaceNeighboursAreIn) {
  // An irregular blob around the origin (negative coordinates too): random voxels of a ball, densest inside.
  Rng rng(11);
  std::vector<std::uint64_t> keys;
  for (int x = -9; x <= 9; ++x)
    for (int y = -9; y <= 9; ++y)
      for (int z = -9; z <= 9; ++z)
        if (x * x + y * y + z * z <= 81 && rng.uniform(0.0, 1.0) < (x * x + y * y + z * z < 25 ? 0.97 : 0.7))
          keys.push_back(packVoxel({x, y, z}));
  const VoxelSet blob = VoxelSet::fromKeys(keys, kVoxel);
  const VoxelSet e1 = blob.eroded(1);
  std::size_t expect = 0;
  for (const std::uint64_t k : blob.keys()) {
    const VoxelCoord c = unpackVoxel(k);
    bool all = true;
    for (const VoxelCoord d : {VoxelCoord{1, 0, 0}, VoxelCoord{-1, 0, 0}, VoxelCoord{0, 1, 0}, VoxelCoord{0, -1, 0},
                               VoxelCoord{0, 0, 1}, VoxelCoord{0, 0, -1}})
      all = all && std::binary_search(blob.keys().begin(), blob.keys().end(), packVoxel({c.x + d.x, c.y + d.y, c.z + d.z}));
    const bool kept = std::binary_search(e1.keys().begin(), e1.keys().end(), k);
    EXPECT_EQ(kept, all) << "voxel " << c.x << " " << c.y << " " << c.z;
    expect += all ? 1 : 0;
  }
  EXPECT_EQ(e1.count(), expect);
  EXPECT_GT(expect, 100u);
  EXPECT_LT(expect, blob.count());
  const VoxelSet e2 = blob.eroded(2), e11 = e1.eroded(1);
  EXPECT_TRUE(std::ranges::equal(e2.keys(), e11.keys()));
  // The eroded set's grid agrees with its keys.
  for (const std::uint64_t k : e1.keys()) {
    const VoxelCoord c = unpackVoxel(k);
    ASSERT_TRUE(e1.contains(Vec3f((c.x + 0.5f) * kVoxel, (c.y + 0.5f) * kVoxel, (c.z + 0.5f) * kVoxel)));
  }
}

TEST(VoxelSet, CopiesAreIndependentAndKeysSorted) {
  const PointCloud cube = unitCube();
  VoxelSet a = VoxelSet::fromPoints(cube.positions, kVoxel);
  VoxelSet b = a;
  EXPECT_EQ(b.count(), a.count());
  EXPECT_EQ(a.intersectionCount(b), a.count());
  a = VoxelSet::fromKeys(std::vector<std::uint64_t>{b.keys()[0], b.keys()[0]}, kVoxel);
  EXPECT_EQ(a.count(), 1u);
  EXPECT_EQ(b.count(), 8000u - 5832u);
  const auto k = b.keys();
  for (std::size_t i = 1; i < k.size(); ++i) EXPECT_LT(k[i - 1], k[i]);
}

TEST(VoxelSet, BadInputThrows) {
  EXPECT_THROW(VoxelSet(0.f), InvalidArgument);
  EXPECT_THROW(VoxelSet(-1.f), InvalidArgument);
  EXPECT_THROW(VoxelSet(std::numeric_limits<float>::quiet_NaN()), InvalidArgument);
  const std::vector<Vec3f> nan = {{0.f, std::numeric_limits<float>::quiet_NaN(), 0.f}};
  EXPECT_THROW(VoxelSet::fromPoints(nan, kVoxel), InvalidArgument);
  const std::vector<Vec3f> far = {{1e6f, 0.f, 0.f}};
  EXPECT_THROW(VoxelSet::fromPoints(far, kVoxel), InvalidArgument);
  const VoxelSet a(0.05f), b(0.1f);
  EXPECT_THROW(static_cast<void>(a.intersectionCount(b)), InvalidArgument);
  EXPECT_THROW(static_cast<void>(a.indicesIn(b)), InvalidArgument);
  EXPECT_THROW(static_cast<void>(a.dilated(-1)), InvalidArgument);
  EXPECT_EQ(VoxelSet::fromPoints({}, kVoxel).count(), 0u);
  EXPECT_EQ(VoxelSet::solidFromPoints({}, kVoxel).count(), 0u);
}

TEST(PairwiseOverlaps, MatchesIntersectionCountsAndSkipsGroups) {
  const PointCloud cube = unitCube();
  std::vector<VoxelSet> sets;
  for (const double x : {0.0, 0.5, 0.25, 3.0})
    sets.push_back(VoxelSet::solidFromPoints(cube.positions, kVoxel, Pose::translation({x, 0.0, 0.0})));
  const std::vector<std::int32_t> groups = {0, 1, 0, 2};  // sets 0 and 2 are one object's two poses
  const auto pairs = pairwiseOverlaps(sets, groups);
  ASSERT_EQ(pairs.size(), 2u);  // (0,1) and (1,2); set 3 overlaps nothing, (0,2) is one group
  EXPECT_EQ(pairs[0].a, 0u);
  EXPECT_EQ(pairs[0].b, 1u);
  EXPECT_EQ(pairs[0].count, sets[0].intersectionCount(sets[1]));
  EXPECT_EQ(pairs[1].a, 1u);
  EXPECT_EQ(pairs[1].b, 2u);
  EXPECT_EQ(pairs[1].count, sets[1].intersectionCount(sets[2]));
  EXPECT_TRUE(pairwiseOverlaps({}, {}).empty());
  // Sides: only pairs across sides (set 0 and 1 on side 0, 2 and 3 on side 1).
  const std::vector<std::int32_t> all_groups = {0, 1, 2, 3};
  const std::vector<std::uint8_t> sides = {0, 0, 1, 1};
  const auto across = pairwiseOverlaps(sets, all_groups, sides);
  for (const auto& p : across) EXPECT_NE(sides[p.a], sides[p.b]);
  ASSERT_EQ(across.size(), 2u);  // (0,2) and (1,2)
  EXPECT_EQ(across[0].count, sets[0].intersectionCount(sets[2]));
  EXPECT_THROW(pairwiseOverlaps(sets, all_groups, std::vector<std::uint8_t>{0}), InvalidArgument);
  EXPECT_THROW(pairwiseOverlaps(sets, std::vector<std::int32_t>{0}), InvalidArgument);
}

}  // namespace
}  // namespace rescan::vdb
