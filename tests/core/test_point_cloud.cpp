#include <gtest/gtest.h>

#include <cmath>

#include "engine/core/error.h"
#include "engine/core/mesh.h"
#include "tests/support/fixtures.h"

using namespace rescan;

TEST(PointCloud, ValidateNamesTheBadAttribute) {
  PointCloud c = fixtures::randomCloud(10, 1);
  EXPECT_NO_THROW(c.validate());
  c.radius.pop_back();
  try {
    c.validate("scan.ply");
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("radius"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("scan.ply"), std::string::npos);
  }
}

TEST(PointCloud, SubsetKeepsAttributesInOrder) {
  const PointCloud c = fixtures::randomCloud(20, 2);
  const std::vector<std::uint32_t> idx = {5, 1, 19};
  const PointCloud s = subset(c, idx);
  ASSERT_EQ(s.size(), 3u);
  for (std::size_t k = 0; k < idx.size(); ++k) {
    EXPECT_EQ(s.positions[k], c.positions[idx[k]]);
    EXPECT_EQ(s.colors[k], c.colors[idx[k]]);
    EXPECT_EQ(s.instance_id[k], c.instance_id[idx[k]]);
  }
  const std::vector<std::uint32_t> bad = {20};
  EXPECT_THROW(subset(c, bad), InvalidArgument);
}

TEST(PointCloud, TransformedMovesPointsAndTurnsNormals) {
  PointCloud c;
  c.positions = {Vec3f(1, 0, 0)};
  c.normals = {Vec3f(1, 0, 0)};
  const PointCloud t = transformed(c, Pose::floor(2, 0, M_PI / 2));
  EXPECT_LT((t.positions[0] - Vec3f(2, 0, -1)).norm(), 1e-6f);
  EXPECT_LT((t.normals[0] - Vec3f(0, 0, -1)).norm(), 1e-6f);
}

TEST(PointCloud, ConcatenateKeepsCommonAttributes) {
  PointCloud a = fixtures::randomCloud(5, 3), b = fixtures::randomCloud(7, 4);
  b.colors.clear();
  const PointCloud ab = concatenate(a, b);
  EXPECT_EQ(ab.size(), 12u);
  EXPECT_FALSE(ab.hasColors());
  EXPECT_TRUE(ab.hasNormals());
  EXPECT_EQ(ab.positions[5], b.positions[0]);
  EXPECT_EQ(concatenate(PointCloud{}, b).size(), 7u);
}

TEST(PointCloud, AppendFromChecksAttributes) {
  const PointCloud src = fixtures::randomCloud(3, 5);
  PointCloud dst;
  dst.appendFrom(src, 2);
  dst.appendFrom(src, 0);
  ASSERT_EQ(dst.size(), 2u);
  EXPECT_EQ(dst.class_id[1], src.class_id[0]);
  PointCloud bare;
  bare.positions = {Vec3f::Zero()};
  EXPECT_THROW(dst.appendFrom(bare, 0), InvalidArgument);
}

TEST(PointCloud, FirstNonFinite) {
  PointCloud c = fixtures::randomCloud(4, 6);
  EXPECT_EQ(firstNonFinite(c), -1);
  c.positions[2].y() = std::numeric_limits<float>::infinity();
  EXPECT_EQ(firstNonFinite(c), 2);
}

TEST(TriangleMesh, AreaAndValidate) {
  TriangleMesh m = fixtures::boxMesh(Vec3f(0, 0, 0), Vec3f(1, 2, 3));
  EXPECT_NEAR(m.area(), 2 * (1 * 2 + 2 * 3 + 1 * 3), 1e-9);
  EXPECT_NO_THROW(m.validate());
  m.faces.push_back({0, 1, 8});
  EXPECT_THROW(m.validate(), InvalidArgument);
}
