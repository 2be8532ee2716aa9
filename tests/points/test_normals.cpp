#include "engine/points/normals.h"

#include <gtest/gtest.h>

#include <cmath>

#include "engine/core/error.h"
#include "engine/core/random.h"
#include "tests/points/thread_helpers.h"
#include "tests/support/fixtures.h"

namespace rescan::points {
namespace {

using testing::withThreads;

// NormalParams with one field changed (designated initialisers would warn about the optional viewpoint).
template <typename F>
NormalParams paramsWith(F&& change) {
  NormalParams p;
  change(p);
  return p;
}

void expectUnitFinite(const PointCloud& c) {
  ASSERT_EQ(c.normals.size(), c.size());
  for (const auto& n : c.normals) {
    ASSERT_TRUE(n.allFinite());
    ASSERT_NEAR(n.norm(), 1.f, 1e-5f);
  }
}

PointCloud floorGrid(float size, float spacing, float noise, std::uint64_t seed) {
  Rng rng(seed);
  PointCloud c;
  const int n = static_cast<int>(std::round(size / spacing));
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j)
      c.positions.emplace_back(spacing * static_cast<float>(i) + static_cast<float>(rng.normal(0, noise)),
                               static_cast<float>(rng.normal(0, noise)),
                               spacing * static_cast<float>(j) + static_cast<float>(rng.normal(0, noise)));
  return c;
}

TEST(Normals, PlaneFacesUp) {
  auto c = floorGrid(1.f, 0.01f, 0.f, 1);
  const auto r = estimateNormals(c);
  EXPECT_EQ(r.estimated, c.size());
  EXPECT_EQ(r.fallback, 0u);
  expectUnitFinite(c);
  for (const auto& n : c.normals) ASSERT_GT(n.y(), 0.99999f);
}

TEST(Normals, NoisyPlaneStaysClose) {
  auto c = floorGrid(1.f, 0.01f, 0.001f, 2);  // 1 mm noise on a 1 cm grid
  estimateNormals(c, paramsWith([](NormalParams& p) { p.k = 24; }));
  expectUnitFinite(c);
  double mean_cos = 0;
  std::size_t off = 0;
  for (const auto& n : c.normals) {
    mean_cos += n.y();
    off += n.y() < std::cos(15.0 * M_PI / 180.0);
  }
  mean_cos /= static_cast<double>(c.size());
  EXPECT_GT(mean_cos, 0.98);
  EXPECT_LT(off, c.size() / 100);
}

TEST(Normals, RoomFloorUpWallsTowardsCentre) {
  auto room = fixtures::segmentedRoom(0.05f);
  const auto r = estimateNormals(room);
  EXPECT_EQ(r.estimated + r.fallback, room.size());
  EXPECT_EQ(r.fallback, 0u);
  expectUnitFinite(room);
  std::size_t walls = 0, floors = 0;
  for (std::size_t i = 0; i < room.size(); ++i) {
    const Vec3f& p = room.positions[i];
    const Vec3f& n = room.normals[i];
    if (room.class_id[i] == 2 && p.x() > 0.3f && p.x() < 3.7f && p.z() > 0.3f && p.z() < 3.7f &&
        (std::abs(p.x() - 2.f) > 1.2f || std::abs(p.z() - 1.9f) > 0.8f)) {  // away from walls and furniture
      EXPECT_GT(n.y(), 0.99f) << "floor point " << i;
      ++floors;
    }
    if (room.class_id[i] == 1 && p.y() > 0.3f && p.y() < 2.2f) {
      Vec3f inward(2.f - p.x(), 0.f, 2.f - p.z());
      // Wall points away from the corners: the normal is the wall's axis, pointing into the room.
      if (std::min({p.x(), 4.f - p.x(), p.z(), 4.f - p.z()}) > 0.05f) continue;  // only the slab faces
      if (std::min(std::abs(p.x() - 2.f), std::abs(p.z() - 2.f)) > 1.7f) continue;  // near a corner
      const Vec3f axis = std::abs(inward.x()) > std::abs(inward.z()) ? Vec3f(inward.x() > 0 ? 1.f : -1.f, 0, 0)
                                                                       : Vec3f(0, 0, inward.z() > 0 ? 1.f : -1.f);
      EXPECT_GT(n.dot(axis), 0.99f) << "wall point " << i << " at " << p.transpose();
      ++walls;
    }
    // The table top (y = 0.75) is horizontal: up.
    if (room.class_id[i] == 7 && std::abs(p.y() - 0.75f) < 1e-4f && p.x() > 1.6f && p.x() < 2.4f && p.z() > 1.6f &&
        p.z() < 2.2f) {
      EXPECT_GT(n.y(), 0.99f) << "table top " << i;
    }
  }
  EXPECT_GT(floors, 1000u);
  EXPECT_GT(walls, 1000u);
}

TEST(Normals, BoxTowardsViewpoint) {
  auto box = fixtures::boxSurface({0, 0, 0}, {1, 1, 1}, 0.02f);
  const auto truth = box.normals;
  const Vec3f eye(5.f, 0.5f, 0.5f);
  estimateNormals(box, {.viewpoint = eye});
  expectUnitFinite(box);
  std::size_t checked = 0;
  for (std::size_t i = 0; i < box.size(); ++i) {
    const Vec3f& p = box.positions[i];
    if ((p.array() < 0.1f || p.array() > 0.9f).count() > 1) continue;  // near an edge
    const Vec3f& t = truth[i];
    if (std::abs(t.y()) > 0.5f) {
      EXPECT_GT(box.normals[i].y(), 0.99f);  // top and bottom: up
    } else {
      const float s = t.dot(eye - p) > 0 ? 1.f : -1.f;  // the true axis, turned towards the eye
      EXPECT_GT(box.normals[i].dot(s * t), 0.99f) << "point " << i;
    }
    ++checked;
  }
  EXPECT_GT(checked, 5000u);
}

TEST(Normals, Sphere) {
  // Fibonacci sphere of radius 1 m, about 2.5 cm spacing.
  PointCloud c;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double y = 1.0 - 2.0 * (i + 0.5) / n;
    const double rho = std::sqrt(1.0 - y * y), phi = i * M_PI * (3.0 - std::sqrt(5.0));
    c.positions.emplace_back(static_cast<float>(rho * std::cos(phi)), static_cast<float>(y + 1.5),
                             static_cast<float>(rho * std::sin(phi)));
  }
  estimateNormals(c, paramsWith([](NormalParams& p) { p.up_cos = 0.8f; }));
  expectUnitFinite(c);
  const Vec3f centre(0, 1.5f, 0);
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Vec3f radial = (c.positions[i] - centre).normalized();
    const Vec3f& nrm = c.normals[i];
    ASSERT_GT(std::abs(nrm.dot(radial)), 0.995f) << "point " << i;
    if (std::abs(nrm.y()) > 0.8f)
      EXPECT_GT(nrm.y(), 0.f);
    else
      EXPECT_LT(nrm.dot(radial), 0.f) << "towards the vertical axis: inward";
  }
}

TEST(Normals, FallbackForSparseAndCoincidentPoints) {
  PointCloud c;
  c.positions = {Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(1.05f, 0, 0), Vec3f(5, 5, 5), Vec3f(5, 5, 5),
                 Vec3f(5, 5, 5), Vec3f(5, 5, 5)};
  c.normals.assign(c.size(), Vec3f::UnitX());
  const auto r = estimateNormals(c, paramsWith([](NormalParams& p) { p.max_radius = 0.1f; }));
  EXPECT_EQ(r.estimated, 0u);
  EXPECT_EQ(r.fallback, c.size());
  for (const auto& n : c.normals) EXPECT_EQ(n, Vec3f::UnitY());
  PointCloud empty;
  const auto e = estimateNormals(empty);
  EXPECT_EQ(e.estimated + e.fallback, 0u);
  EXPECT_TRUE(empty.normals.empty());
}

TEST(Normals, DeterministicAcrossThreadCounts) {
  auto a = fixtures::segmentedRoom(0.03f);
  Rng rng(5);
  for (auto& p : a.positions) p += Vec3f(rng.normal(0, 0.003), rng.normal(0, 0.003), rng.normal(0, 0.003));
  auto b = a, c = a;
  const auto ra = withThreads(1, [&] { return estimateNormals(a); });
  const auto rb = withThreads(2, [&] { return estimateNormals(b); });
  const auto rc = estimateNormals(c);  // the default arena
  EXPECT_EQ(a.normals, b.normals);
  EXPECT_EQ(a.normals, c.normals);
  EXPECT_EQ(ra.estimated, rb.estimated);
  EXPECT_EQ(ra.fallback, rc.fallback);
  expectUnitFinite(a);
}

TEST(Normals, RejectsBadParams) {
  auto c = fixtures::boxSurface({0, 0, 0}, {1, 1, 1}, 0.1f);
  EXPECT_THROW(estimateNormals(c, paramsWith([](NormalParams& p) { p.k = 2; })), InvalidArgument);
  EXPECT_THROW(estimateNormals(c, paramsWith([](NormalParams& p) { p.max_radius = 0.f; })), InvalidArgument);
  EXPECT_THROW(estimateNormals(c, paramsWith([](NormalParams& p) { p.up_cos = 1.5f; })), InvalidArgument);
  EXPECT_THROW(estimateNormals(c, {.viewpoint = Vec3f(NAN, 0, 0)}), InvalidArgument);
  auto bad = c;
  bad.class_id.assign(3, 1);
  EXPECT_THROW(estimateNormals(bad), InvalidArgument);
}

}  // namespace
}  // namespace rescan::points
