#include "engine/points/sampling.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <tuple>

#include "engine/core/error.h"
#include "engine/core/random.h"
#include "engine/points/grid_index.h"
#include "tests/points/thread_helpers.h"
#include "tests/support/fixtures.h"

namespace rescan::points {
namespace {

using testing::withThreads;

// Smallest pairwise distance among the points at `idx`, brute force.
float minPairDistance(const PointCloud& c, const std::vector<std::uint32_t>& idx) {
  float best = std::numeric_limits<float>::infinity();
  for (std::size_t a = 0; a < idx.size(); ++a)
    for (std::size_t b = a + 1; b < idx.size(); ++b)
      best = std::min(best, (c.positions[idx[a]] - c.positions[idx[b]]).norm());
  return best;
}

// Every point not in `idx` has a point of `idx` closer than r (brute force).
std::size_t countUncovered(const PointCloud& c, const std::vector<std::uint32_t>& idx, float r) {
  std::vector<bool> kept(c.size(), false);
  for (auto i : idx) kept[i] = true;
  std::size_t bad = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (kept[i]) continue;
    bool covered = false;
    for (auto j : idx) covered = covered || (c.positions[i] - c.positions[j]).squaredNorm() < r * r;
    bad += !covered;
  }
  return bad;
}

TEST(PoissonDisk, MinimumDistanceAndMaximalityOnRandomCloud) {
  const auto cloud = fixtures::randomCloud(4000, 21, 0.f, 1.f);
  const float r = 0.12f;
  const auto idx = poissonDiskIndices(cloud, {.radius = r, .seed = 5});
  ASSERT_GT(idx.size(), 50u);
  ASSERT_LT(idx.size(), 2000u);
  EXPECT_TRUE(std::is_sorted(idx.begin(), idx.end()));
  EXPECT_EQ(std::adjacent_find(idx.begin(), idx.end()), idx.end());
  EXPECT_GE(minPairDistance(cloud, idx), r);
  EXPECT_EQ(countUncovered(cloud, idx, r), 0u);
}

TEST(PoissonDisk, SurfaceCloudDensityAndMaximality) {
  // A 1 m box surface at 5 mm, thinned to 3 cm: a maximal random packing keeps roughly 0.7 A / r^2
  // points on a surface of area A (random sequential adsorption covers about 55% of the plane).
  const auto cloud = fixtures::boxSurface({0, 0, 0}, {1, 1, 1}, 0.01f);
  const float r = 0.04f;
  const auto idx = poissonDiskIndices(cloud, {.radius = r, .seed = 1});
  const double expect = 0.7 * 6.0 / (r * r);
  EXPECT_GT(static_cast<double>(idx.size()), 0.75 * expect);
  EXPECT_LT(static_cast<double>(idx.size()), 1.25 * expect);
  EXPECT_GE(minPairDistance(cloud, idx), r);
  EXPECT_EQ(countUncovered(cloud, idx, r), 0u);
}

TEST(PoissonDisk, DeterministicAcrossThreadsAndSeeds) {
  const auto cloud = fixtures::segmentedRoom(0.02f);
  const PoissonDiskParams p{.radius = 0.03f, .seed = 42};
  const auto one = withThreads(1, [&] { return poissonDiskIndices(cloud, p); });
  const auto two = withThreads(2, [&] { return poissonDiskIndices(cloud, p); });
  EXPECT_EQ(one, two);
  EXPECT_EQ(one, poissonDiskIndices(cloud, p));
  const auto other = poissonDiskIndices(cloud, {.radius = 0.03f, .seed = 43});
  EXPECT_NE(one, other);
  // A different seed gives a different, equally dense set.
  EXPECT_NEAR(static_cast<double>(other.size()), static_cast<double>(one.size()), 0.03 * static_cast<double>(one.size()));
}

TEST(PoissonDisk, DuplicatesKeepOne) {
  PointCloud c;
  for (int rep = 0; rep < 3; ++rep)
    for (int i = 0; i < 50; ++i) c.positions.emplace_back(0.01f * static_cast<float>(i), 0.f, 0.f);
  const auto idx = poissonDiskIndices(c, {.radius = 0.005f, .seed = 3});
  EXPECT_EQ(idx.size(), 50u);  // one copy of each position
  std::set<float> xs;
  for (auto i : idx) xs.insert(c.positions[i].x());
  EXPECT_EQ(xs.size(), 50u);
}

TEST(PoissonDisk, KeepsAttributesAndHandlesEdgeCases) {
  const auto cloud = fixtures::randomCloud(500, 4, 0.f, 1.f);
  const auto idx = poissonDiskIndices(cloud, {.radius = 0.2f});
  const auto sub = poissonDisk(cloud, {.radius = 0.2f});
  ASSERT_EQ(sub.size(), idx.size());
  ASSERT_EQ(sub.class_id.size(), idx.size());
  for (std::size_t k = 0; k < idx.size(); ++k) {
    EXPECT_EQ(sub.positions[k], cloud.positions[idx[k]]);
    EXPECT_EQ(sub.class_id[k], cloud.class_id[idx[k]]);
    EXPECT_EQ(sub.instance_id[k], cloud.instance_id[idx[k]]);
  }
  EXPECT_TRUE(poissonDiskIndices(PointCloud{}, {.radius = 0.1f}).empty());
  PointCloud single;
  single.positions.emplace_back(1.f, 2.f, 3.f);
  EXPECT_EQ(poissonDiskIndices(single, {.radius = 0.1f}), std::vector<std::uint32_t>{0});
  EXPECT_THROW(poissonDiskIndices(cloud, {.radius = 0.f}), InvalidArgument);
  EXPECT_THROW(poissonDiskIndices(cloud, {.radius = -1.f}), InvalidArgument);
  PointCloud far;
  far.positions = {Vec3f(0, 0, 0), Vec3f(1e7f, 0, 0)};
  EXPECT_THROW(poissonDiskIndices(far, {.radius = 0.01f}), InvalidArgument);
  PointCloud bad = cloud;
  bad.normals.pop_back();
  EXPECT_THROW(poissonDiskIndices(bad, {.radius = 0.1f}), InvalidArgument);
}

TEST(PoissonDisk, LevelsAreNestedAndSpaced) {
  auto cloud = fixtures::boxSurface({0, 0, 0}, {0.8f, 0.5f, 0.6f}, 0.004f, 5, 3);
  const auto levels = buildLevels(cloud, 9);
  auto key = [](const Vec3f& p) { return std::tuple<float, float, float>(p.x(), p.y(), p.z()); };
  const PointCloud* finer = &cloud;
  for (int i = 0; i < 4; ++i) {
    const auto& lv = levels.level[i];
    const float r = kLevelRadii[i];
    EXPECT_EQ(levels.radius[i], r);
    ASSERT_FALSE(lv.empty());
    EXPECT_LT(lv.size(), finer->size()) << "level " << i;
    ASSERT_EQ(lv.radius.size(), lv.size());
    EXPECT_TRUE(std::all_of(lv.radius.begin(), lv.radius.end(), [&](float x) { return x == r; }));
    EXPECT_EQ(lv.class_id.size(), lv.size());
    // Subset of the finer level.
    std::vector<std::tuple<float, float, float>> finer_keys;
    for (const auto& p : finer->positions) finer_keys.push_back(key(p));
    std::sort(finer_keys.begin(), finer_keys.end());
    for (const auto& p : lv.positions) ASSERT_TRUE(std::binary_search(finer_keys.begin(), finer_keys.end(), key(p))) << "level " << i;
    // Spacing: no other point of the level within r; every point of the finer level covered within r.
    const GridIndex grid(lv.positions, r);
    std::vector<Neighbor> nb;
    for (std::size_t k = 0; k < lv.size(); ++k) {
      grid.radius(lv.positions[k], r * 0.9999f, nb);
      ASSERT_EQ(nb.size(), 1u) << "level " << i << " point " << k;
    }
    for (const auto& p : finer->positions) {
      grid.radius(p, r, nb);
      ASSERT_FALSE(nb.empty()) << "level " << i;
    }
    finer = &lv;
  }
  EXPECT_EQ(buildLevels(cloud, 9).level[3].positions, levels.level[3].positions);
}

// ---------------------------------------------------------------------------------------------------------

TEST(SampleMesh, CountAndPointsOnSurfaceWithFaceNormals) {
  const auto mesh = fixtures::boxMesh({0, 0, 0}, {1, 2, 0.5f});  // area 2 (2 + 0.5 + 1) = 7 m^2
  const auto c = sampleMesh(mesh, {.density = 1000.0, .seed = 3});
  ASSERT_EQ(c.size(), 7000u);
  ASSERT_EQ(c.normals.size(), c.size());
  const Vec3f mx(1, 2, 0.5f);
  int per_axis[3] = {0, 0, 0};
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Vec3f& p = c.positions[i];
    ASSERT_TRUE((p.array() >= -1e-6f).all() && (p.array() <= mx.array() + 1e-6f).all());
    int face_axis = -1;
    float sign = 0;
    for (int a = 0; a < 3; ++a) {
      if (std::abs(p[a]) < 1e-5f) face_axis = a, sign = -1;
      if (std::abs(p[a] - mx[a]) < 1e-5f) face_axis = a, sign = 1;
    }
    ASSERT_GE(face_axis, 0) << "point off the surface";
    Vec3f want = Vec3f::Zero();
    want[face_axis] = sign;
    EXPECT_GT(c.normals[i].dot(want), 0.9999f) << "outward face normal";
    ++per_axis[face_axis];
  }
  // Area-weighted: the x faces hold 1/7 of the area, y faces 0.5/7... (x: 2*0.5*2=2, y: 2*0.5=1, z: 2*2=4).
  EXPECT_NEAR(per_axis[0] / 7000.0, 2.0 / 7.0, 0.02);
  EXPECT_NEAR(per_axis[1] / 7000.0, 1.0 / 7.0, 0.02);
  EXPECT_NEAR(per_axis[2] / 7000.0, 4.0 / 7.0, 0.02);
}

TEST(SampleMesh, UniformWithinTriangleAndDegenerateFacesSkipped) {
  TriangleMesh m;
  m.vertices.positions = {Vec3f(0, 0, 0), Vec3f(2, 0, 0), Vec3f(0, 1, 0), Vec3f(1, 0, 0), Vec3f(3, 0, 0)};
  m.faces = {{0, 1, 2}, {0, 3, 4}, {1, 1, 2}};  // the last two have zero area
  const auto c = sampleMesh(m, {.density = 20000.0, .seed = 8});
  ASSERT_EQ(c.size(), 20000u);
  Vec3d mean = Vec3d::Zero();
  for (const auto& p : c.positions) {
    ASSERT_NEAR(p.z(), 0.f, 1e-7f);
    ASSERT_GE(p.x(), -1e-6f);
    ASSERT_GE(p.y(), -1e-6f);
    ASSERT_LE(p.x() / 2.f + p.y(), 1.f + 1e-5f);
    mean += p.cast<double>();
  }
  mean /= static_cast<double>(c.size());
  EXPECT_NEAR(mean.x(), 2.0 / 3.0, 0.01);  // centroid
  EXPECT_NEAR(mean.y(), 1.0 / 3.0, 0.01);
  for (const auto& n : c.normals) EXPECT_NEAR(n.z(), 1.f, 1e-6f);  // counter-clockwise seen from +Z
}

TEST(SampleMesh, LabelsFromNearestVertex) {
  // A long, skewed triangle: the nearest vertex is not always the one of largest barycentric weight.
  TriangleMesh m;
  m.vertices.positions = {Vec3f(0, 0, 0), Vec3f(4, 0, 0), Vec3f(3.5f, 0.5f, 0)};
  m.vertices.colors = {Rgb{255, 0, 0}, Rgb{0, 255, 0}, Rgb{0, 0, 255}};
  m.vertices.class_id = {3, 5, 7};
  m.vertices.instance_id = {10, 11, kNoInstance};
  m.faces = {{0, 1, 2}};
  const auto c = sampleMesh(m, {.density = 5000.0, .seed = 2});
  ASSERT_EQ(c.size(), 5000u);
  ASSERT_EQ(c.colors.size(), c.size());
  ASSERT_EQ(c.class_id.size(), c.size());
  ASSERT_EQ(c.instance_id.size(), c.size());
  int seen[3] = {0, 0, 0};
  for (std::size_t i = 0; i < c.size(); ++i) {
    float d[3];
    for (int v = 0; v < 3; ++v) d[v] = (c.positions[i] - m.vertices.positions[static_cast<std::size_t>(v)]).norm();
    const auto v = static_cast<std::size_t>(std::min_element(d, d + 3) - d);
    float second = std::numeric_limits<float>::infinity();
    for (std::size_t u = 0; u < 3; ++u)
      if (u != v) second = std::min(second, d[u]);
    if (second - d[v] < 1e-5f) continue;  // on a Voronoi boundary within rounding
    EXPECT_EQ(c.class_id[i], m.vertices.class_id[v]) << "point " << i;
    EXPECT_EQ(c.instance_id[i], m.vertices.instance_id[v]);
    EXPECT_EQ(c.colors[i], m.vertices.colors[v]);
    ++seen[v];
  }
  for (int v = 0; v < 3; ++v) EXPECT_GT(seen[v], 100) << "vertex " << v;
}

TEST(SampleMesh, InterpolatesVertexNormals) {
  TriangleMesh m;
  m.vertices.positions = {Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0)};
  m.vertices.normals = {Vec3f(1, 0, 0), Vec3f(0, 1, 0), Vec3f(0, 0, 1)};
  m.faces = {{0, 1, 2}};
  const auto c = sampleMesh(m, {.density = 2000.0});
  ASSERT_EQ(c.size(), 1000u);
  for (std::size_t i = 0; i < c.size(); ++i) {
    // Barycentric weights of (x, y) on this triangle are (1 - x - y, x, y).
    const Vec3f& p = c.positions[i];
    const Vec3f want = Vec3f(1 - p.x() - p.y(), p.x(), p.y()).normalized();
    EXPECT_GT(c.normals[i].dot(want), 0.9999f);
    EXPECT_NEAR(c.normals[i].norm(), 1.f, 1e-5f);
  }
}

TEST(SampleMesh, DeterministicAndSeeded) {
  const auto mesh = fixtures::boxMesh({0, 0, 0}, {3, 2, 4});
  const MeshSampleParams p{.density = 2000.0, .seed = 77};
  const auto a = withThreads(1, [&] { return sampleMesh(mesh, p); });
  const auto b = withThreads(2, [&] { return sampleMesh(mesh, p); });
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_EQ(a.normals, b.normals);
  const auto other = sampleMesh(mesh, {.density = 2000.0, .seed = 78});
  EXPECT_EQ(other.size(), a.size());
  EXPECT_NE(other.positions, a.positions);
}

TEST(SampleMesh, EdgeCasesAndErrors) {
  EXPECT_TRUE(sampleMesh(TriangleMesh{}).empty());
  auto mesh = fixtures::boxMesh({0, 0, 0}, {1, 1, 1});
  EXPECT_THROW(sampleMesh(mesh, {.density = 0.0}), InvalidArgument);
  EXPECT_THROW(sampleMesh(mesh, {.density = -5.0}), InvalidArgument);
  EXPECT_THROW(sampleMesh(mesh, {.density = 1e6, .max_points = 1000}), InvalidArgument);
  EXPECT_EQ(sampleMesh(mesh, {.density = 1000.0 / 6.0, .max_points = 1000}).size(), 1000u);  // exactly at the cap
  auto bad = mesh;
  bad.faces.push_back({0, 1, 8});
  EXPECT_THROW(sampleMesh(bad), InvalidArgument);
  auto nan = mesh;
  nan.vertices.positions[0].x() = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(sampleMesh(nan), InvalidArgument);
  TriangleMesh flat;  // every face degenerate: no area, no points
  flat.vertices.positions = {Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(2, 0, 0)};
  flat.faces = {{0, 1, 2}};
  EXPECT_TRUE(sampleMesh(flat).empty());
}

}  // namespace
}  // namespace rescan::points
