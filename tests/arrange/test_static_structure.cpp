// RANSAC static structure (engine/arrange/static_structure.h) on a segmented box room: floor, walls, never
// the furniture, never the labels; the oracle switch; determinism; bad input.
#include "engine/arrange/static_structure.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <limits>

#include "engine/core/error.h"
#include "engine/core/random.h"
#include "tests/support/fixtures.h"

namespace rescan::arrange {
namespace {

// The fixture room at 3 cm with seeded noise (1 mm) on positions, labels kept for checking.
PointCloud room() {
  PointCloud r = fixtures::segmentedRoom(0.03f);
  Rng rng(5);
  for (auto& p : r.positions) p += Vec3f(static_cast<float>(rng.normal(0, 0.001)), static_cast<float>(rng.normal(0, 0.001)),
                                         static_cast<float>(rng.normal(0, 0.001)));
  return r;
}

bool isStructure(std::int32_t cls) { return cls == 1 || cls == 2; }

TEST(StaticStructure, FindsFloorAndWallsNotFurniture) {
  const PointCloud r = room();
  const StaticStructure s = detectStaticStructure(r);
  ASSERT_EQ(s.is_static.size(), r.size());
  EXPECT_FALSE(s.oracle_used);
  ASSERT_TRUE(s.has_floor);
  EXPECT_NEAR(s.floor_height, -0.01, 0.015);  // the 2 cm floor slab's two faces
  EXPECT_GT(s.floor.normal.y(), 0.999);
  EXPECT_EQ(s.walls.size(), 4u);
  for (const auto& w : s.walls) EXPECT_LT(std::abs(w.normal.y()), 1e-9);
  EXPECT_NEAR(s.spacing, 0.025, 0.0075);  // 3 cm grids; the 2 cm thick slabs bring faces 2 cm apart
  EXPECT_EQ(s.min_component_points, static_cast<std::size_t>(0.2 / (s.spacing * s.spacing)));
  std::size_t structure = 0, found = 0, furniture_above = 0, furniture_static = 0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    if (isStructure(r.class_id[i])) {
      ++structure;
      found += s.is_static[i];
    } else if (r.positions[i].y() > 0.05f) {  // furniture away from the floor
      ++furniture_above;
      furniture_static += s.is_static[i];
    }
  }
  EXPECT_GT(static_cast<double>(found) / static_cast<double>(structure), 0.97);
  EXPECT_GT(furniture_above, 1000u);
  EXPECT_EQ(furniture_static, 0u);
  const auto dyn = dynamicMask(s);
  for (std::size_t i = 0; i < r.size(); ++i) EXPECT_EQ(dyn[i], s.is_static[i] ? 0 : 1);
}

TEST(StaticStructure, NeverReadsLabelsAndIsDeterministic) {
  const PointCloud r = room();
  PointCloud unlabelled = r;
  unlabelled.class_id.clear();
  unlabelled.instance_id.clear();
  const StaticStructure a = detectStaticStructure(r), b = detectStaticStructure(unlabelled), c = detectStaticStructure(r);
  EXPECT_EQ(a.is_static, b.is_static);
  EXPECT_EQ(a.is_static, c.is_static);
  EXPECT_EQ(a.walls.size(), b.walls.size());
  {  // RANSAC counts its hypotheses in parallel: one thread gives the same answer
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    const StaticStructure serial = detectStaticStructure(r);
    EXPECT_EQ(a.is_static, serial.is_static);
    ASSERT_EQ(a.walls.size(), serial.walls.size());
    for (std::size_t w = 0; w < a.walls.size(); ++w) EXPECT_EQ(a.walls[w].offset, serial.walls[w].offset);
  }
  StaticParams other;
  other.seed = 99;
  const StaticStructure d = detectStaticStructure(r, other);
  std::size_t diff = 0;
  for (std::size_t i = 0; i < r.size(); ++i) diff += a.is_static[i] != d.is_static[i];
  EXPECT_LT(static_cast<double>(diff) / static_cast<double>(r.size()), 0.01);  // another seed, the same structure
}

TEST(StaticStructure, WorksWithoutNormals) {
  PointCloud r = room();
  const std::vector<std::int32_t> cls = r.class_id;
  r.clearAttributes();
  const StaticStructure s = detectStaticStructure(r);
  ASSERT_TRUE(s.has_floor);
  EXPECT_GE(s.walls.size(), 4u);
  std::size_t structure = 0, found = 0;
  for (std::size_t i = 0; i < r.size(); ++i)
    if (isStructure(cls[i])) {
      ++structure;
      found += s.is_static[i];
    }
  EXPECT_GT(static_cast<double>(found) / static_cast<double>(structure), 0.95);
}

TEST(StaticStructure, SmallPiecesAndLowVerticalPlanesAreNotStructure) {
  // A 3 x 3 m floor, a 0.8 m high 2 m wide panel (like a sofa back) and a small 0.3 x 0.3 m floor patch
  // far away (coplanar with the floor but disconnected).
  PointCloud c = fixtures::boxSurface({0, 0, 0}, {3, 0, 3}, 0.02f);
  const PointCloud panel = fixtures::boxSurface({0.5f, 0.02f, 1.5f}, {2.5f, 0.8f, 1.5f}, 0.02f);
  const PointCloud patch = fixtures::boxSurface({6, 0, 6}, {6.3f, 0, 6.3f}, 0.02f);
  const std::size_t n_floor = c.size();
  c = concatenate(concatenate(c, panel), patch);
  const StaticStructure s = detectStaticStructure(c);
  ASSERT_TRUE(s.has_floor);
  EXPECT_TRUE(s.walls.empty());
  for (std::size_t i = n_floor; i < c.size(); ++i) {
    if (c.positions[i].y() > 0.05f) {
      EXPECT_EQ(s.is_static[i], 0) << i;
    }
    if (i >= n_floor + panel.size()) {
      EXPECT_EQ(s.is_static[i], 0) << "patch point " << i;
    }
  }
  // The same panel 2.5 m high is a wall.
  PointCloud tall = fixtures::boxSurface({0, 0, 0}, {3, 0, 3}, 0.02f);
  tall = concatenate(tall, fixtures::boxSurface({0.5f, 0.02f, 1.5f}, {2.5f, 2.5f, 1.5f}, 0.02f));
  EXPECT_EQ(detectStaticStructure(tall).walls.size(), 1u);
}

TEST(StaticStructure, OracleIsExplicitAndMarked) {
  const PointCloud r = room();
  const StaticStructure o = oracleStaticMask(r, {1, 2});
  EXPECT_TRUE(o.oracle_used);
  for (std::size_t i = 0; i < r.size(); ++i) EXPECT_EQ(o.is_static[i], isStructure(r.class_id[i]) ? 1 : 0);
  StaticParams p;
  p.oracle_from_labels = true;
  p.oracle_classes = {1, 2};
  const StaticStructure q = detectStaticStructure(r, p);
  EXPECT_TRUE(q.oracle_used);
  EXPECT_EQ(q.is_static, o.is_static);
  PointCloud unlabelled = r;
  unlabelled.class_id.clear();
  EXPECT_THROW(oracleStaticMask(unlabelled, {1, 2}), InvalidArgument);
  EXPECT_THROW(detectStaticStructure(unlabelled, p), InvalidArgument);
}

TEST(StaticStructure, EmptyAndBadInput) {
  const StaticStructure e = detectStaticStructure(PointCloud{});
  EXPECT_TRUE(e.is_static.empty());
  EXPECT_FALSE(e.has_floor);
  PointCloud few;
  few.positions = {{0, 0, 0}, {1, 0, 0}};
  EXPECT_EQ(detectStaticStructure(few).static_points, 0u);
  PointCloud nan = few;
  nan.positions[1].y() = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(detectStaticStructure(nan), InvalidArgument);
  PointCloud bad_normals = few;
  bad_normals.normals.resize(1);
  EXPECT_THROW(detectStaticStructure(bad_normals), InvalidArgument);
  for (int k = 0; k < 5; ++k) {
    StaticParams p;
    if (k == 0) p.inlier_distance = 0.f;
    if (k == 1) p.floor_max_angle_deg = 95.f;
    if (k == 2) p.iterations = 0;
    if (k == 3) p.component_cell = -1.f;
    if (k == 4) p.normal_agreement_deg = 0.f;
    EXPECT_THROW(detectStaticStructure(few, p), InvalidArgument) << "case " << k;
  }
}

}  // namespace
}  // namespace rescan::arrange
