// Coincident points collapsed before any neighbourhood is built, labels copied back (engine/points/distinct.h).
#include "engine/points/distinct.h"

#include <gtest/gtest.h>

#include "engine/core/error.h"
#include "tests/support/fixtures.h"

namespace rescan::points {
namespace {

TEST(Distinct, CloudWithoutCoincidentPointsIsKeptAsIs) {
  PointCloud room = fixtures::randomCloud(5000, 7);
  room.class_id.assign(room.size(), 2);
  room.instance_id.assign(room.size(), 4);
  const DistinctPoints d = collapseDuplicates(room);
  EXPECT_EQ(d.collapsed, 0u);
  EXPECT_TRUE(d.of.empty());
  EXPECT_EQ(d.cloud, room);
  EXPECT_EQ(expandLabels(room, d.cloud, d.of), room);
  // A room built of boxes shares its edges: those points are coincident and collapse.
  EXPECT_GT(collapseDuplicates(fixtures::segmentedRoom()).collapsed, 0u);
}

TEST(Distinct, PilesCollapseToTheirFirstPointInInputOrder) {
  PointCloud c;
  const Vec3f a{1.f, 0.f, 0.f}, b{0.f, 1.f, 0.f};
  for (int i = 0; i < 70000; ++i) c.positions.push_back(i % 2 ? a : b);
  c.positions.push_back({0.f, 1.00004f, 0.f});  // within 0.1 mm of b, in the same cell
  c.positions.push_back({0.f, 1.2f, 0.f});
  c.class_id.assign(c.size(), 3);
  c.instance_id.assign(c.size(), 1);
  c.class_id[1] = 9;  // the first `a` carries its own label: the representative's attributes are kept
  const DistinctPoints d = collapseDuplicates(c);
  ASSERT_EQ(d.cloud.size(), 3u);
  EXPECT_EQ(d.collapsed, c.size() - 3);
  EXPECT_EQ(d.cloud.positions[0], b);  // input order of the representatives: b (point 0), a (point 1), the far one
  EXPECT_EQ(d.cloud.positions[1], a);
  EXPECT_EQ(d.cloud.class_id[1], 9);
  EXPECT_EQ(d.of[0], 0u);
  EXPECT_EQ(d.of[1], 1u);
  EXPECT_EQ(d.of[70000], 0u);
  EXPECT_EQ(d.of[70001], 2u);

  PointCloud labelled = d.cloud;
  labelled.instance_id = {7, 8, 9};
  const PointCloud back = expandLabels(c, labelled, d.of);
  ASSERT_EQ(back.size(), c.size());
  EXPECT_EQ(back.positions, c.positions);  // every input point, in input order
  EXPECT_EQ(back.instance_id[2], 7);
  EXPECT_EQ(back.instance_id[3], 8);
  EXPECT_EQ(back.instance_id[70001], 9);
  EXPECT_EQ(back.class_id[3], 9);  // labels come from the representative
}

TEST(Distinct, BadArgumentsAreRefused) {
  PointCloud c;
  c.positions = {{0, 0, 0}, {0, 0, 0}};
  EXPECT_THROW(collapseDuplicates(c, {.tolerance = 0.f}), InvalidArgument);
  const DistinctPoints d = collapseDuplicates(c);
  EXPECT_THROW(expandLabels(c, c, {0u, 5u}), InvalidArgument);
  EXPECT_THROW(expandLabels(c, d.cloud, {}), InvalidArgument);
}

}  // namespace
}  // namespace rescan::points
