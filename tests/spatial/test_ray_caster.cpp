// RayCaster against closed-form ray-box intersections.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "engine/core/error.h"
#include "engine/core/random.h"
#include "engine/spatial/ray_caster.h"
#include "tests/support/fixtures.h"

namespace rescan::spatial {
namespace {

struct Slab {
  float t = std::numeric_limits<float>::infinity();
  Vec3f normal = Vec3f::Zero();
};

// First entry of a ray into an axis-aligned box (origin outside), by the slab method.
Slab rayBox(const Vec3f& o, const Vec3f& d, const Vec3f& mn, const Vec3f& mx) {
  float t0 = 0.f, t1 = std::numeric_limits<float>::infinity();
  int axis = -1;
  float sign = 0.f;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-12f) {
      if (o[a] < mn[a] || o[a] > mx[a]) return {};
      continue;
    }
    float ta = (mn[a] - o[a]) / d[a], tb = (mx[a] - o[a]) / d[a];
    float s = -1.f;
    if (ta > tb) {
      std::swap(ta, tb);
      s = 1.f;
    }
    if (ta > t0) {
      t0 = ta;
      axis = a;
      sign = s;
    }
    t1 = std::min(t1, tb);
  }
  if (t0 > t1 || axis < 0) return {};
  Slab r;
  r.t = t0;
  r.normal[axis] = sign;
  return r;
}

TEST(RayCaster, MatchesAnalyticBoxIntersections) {
  const Vec3f mn(-0.5f, 0.f, -0.3f), mx(0.7f, 0.8f, 0.4f);
  const TriangleMesh box = fixtures::boxMesh(mn, mx);
  const RayCaster caster(box);
  EXPECT_EQ(caster.faceCount(), 12u);
  Rng rng(3);
  std::vector<Ray> rays;
  for (int i = 0; i < 5000; ++i) {
    // origins on a sphere of radius 3 around the box, aimed at random points near it
    Vec3f o(static_cast<float>(rng.normal()), static_cast<float>(rng.normal()), static_cast<float>(rng.normal()));
    o = o.normalized() * 3.f;
    const Vec3f target(static_cast<float>(rng.uniform(-1, 1)), static_cast<float>(rng.uniform(-0.5, 1.3)), static_cast<float>(rng.uniform(-1, 1)));
    rays.push_back({o, (target - o).normalized(), 0.f, 100.f});
  }
  const auto hits = caster.cast(rays);
  int hit_count = 0;
  for (std::size_t i = 0; i < rays.size(); ++i) {
    const Slab s = rayBox(rays[i].origin, rays[i].direction, mn, mx);
    const bool expect_hit = std::isfinite(s.t);
    // rays grazing an edge may go either way; skip those within 1e-4 of an edge
    if (expect_hit != hits[i].hit()) {
      const Vec3f p = rays[i].origin + rays[i].direction * (expect_hit ? s.t : 0.f);
      int on_edge = 0;
      for (int a = 0; a < 3; ++a) on_edge += std::abs(p[a] - mn[a]) < 1e-3f || std::abs(p[a] - mx[a]) < 1e-3f;
      EXPECT_GE(on_edge, 2) << "ray " << i;
      continue;
    }
    if (!expect_hit) {
      EXPECT_EQ(hits[i].face, kNoHit);
      continue;
    }
    ++hit_count;
    EXPECT_NEAR(hits[i].t, s.t, 1e-4f) << "ray " << i;
    EXPECT_LT(hits[i].face, 12u);
    EXPECT_EQ(hits[i].id, hits[i].face);
    EXPECT_NEAR(hits[i].normal.norm(), 1.f, 1e-5f);
    // the normal points out of the box, and matches the entry face unless the ray enters at an edge
    if (hits[i].normal.dot(s.normal) < 0.99f) {
      const Vec3f p = rays[i].origin + rays[i].direction * s.t;
      int on_edge = 0;
      for (int a = 0; a < 3; ++a) on_edge += std::abs(p[a] - mn[a]) < 1e-3f || std::abs(p[a] - mx[a]) < 1e-3f;
      EXPECT_GE(on_edge, 2) << "ray " << i;
    }
    EXPECT_LT(hits[i].normal.dot(rays[i].direction), 0.f);  // outside rays meet outward faces head on
  }
  EXPECT_GT(hit_count, 1000);
}

TEST(RayCaster, SingleAndBatchAgreeAndRespectRange) {
  TriangleMesh m = fixtures::boxMesh({0, 0, 0}, {1, 1, 1});
  const TriangleMesh second = fixtures::boxMesh({0, 0, 3}, {1, 1, 4});
  const auto base = static_cast<std::uint32_t>(m.vertices.size());
  for (const auto& p : second.vertices.positions) m.vertices.positions.push_back(p);
  for (const auto& f : second.faces) m.faces.push_back({base + f[0], base + f[1], base + f[2]});
  std::vector<std::uint32_t> ids(m.faces.size());
  for (std::size_t f = 0; f < ids.size(); ++f) ids[f] = f < 12 ? 100 : 200;
  const RayCaster caster(m, ids);
  const Ray front{{0.5f, 0.5f, -1.f}, {0, 0, 1}, 0.f, 100.f};
  const RayHit h = caster.cast(front);
  ASSERT_TRUE(h.hit());
  EXPECT_NEAR(h.t, 1.f, 1e-5f);
  EXPECT_EQ(h.id, 100u);
  EXPECT_TRUE(h.normal.isApprox(Vec3f(0, 0, -1), 1e-5f));
  // t_min skips the first box, t_max stops before the second
  EXPECT_EQ(caster.cast(Ray{{0.5f, 0.5f, -1.f}, {0, 0, 1}, 2.5f, 100.f}).id, 200u);
  EXPECT_NEAR(caster.cast(Ray{{0.5f, 0.5f, -1.f}, {0, 0, 1}, 2.5f, 100.f}).t, 4.f, 1e-5f);
  EXPECT_FALSE(caster.cast(Ray{{0.5f, 0.5f, 1.5f}, {0, 0, 1}, 0.f, 1.f}).hit());
  // a non-unit direction: t in units of the direction's length
  EXPECT_NEAR(caster.cast(Ray{{0.5f, 0.5f, -1.f}, {0, 0, 2}, 0.f, 100.f}).t, 0.5f, 1e-5f);
  // a ray starting inside a closed box hits its far wall from behind (no back-face culling)
  const RayHit inside = caster.cast(Ray{{0.5f, 0.5f, 0.5f}, {0, 0, 1}, 0.f, 100.f});
  ASSERT_TRUE(inside.hit());
  EXPECT_NEAR(inside.t, 0.5f, 1e-5f);
  EXPECT_GT(inside.normal.dot(Vec3f(0, 0, 1)), 0.99f);

  // batches (serial and parallel, sizes not multiples of 16) agree with single casts
  Rng rng(5);
  std::vector<Ray> rays;
  for (int i = 0; i < 3001; ++i)
    rays.push_back({{static_cast<float>(rng.uniform(-0.5, 1.5)), static_cast<float>(rng.uniform(-0.5, 1.5)), -2.f}, {0, 0, 1}, 0.f, 10.f});
  const auto par = caster.cast(rays, true);
  const auto ser = caster.cast(rays, false);
  for (std::size_t i = 0; i < rays.size(); ++i) {
    const RayHit one = caster.cast(rays[i]);
    EXPECT_EQ(par[i].face, one.face);
    EXPECT_EQ(ser[i].face, one.face);
    EXPECT_EQ(par[i].t, one.t);
    EXPECT_EQ(ser[i].t, one.t);
  }
}

TEST(RayCaster, EmptyMeshMissesAndBadInputThrows) {
  const RayCaster empty{TriangleMesh{}};
  EXPECT_FALSE(empty.cast(Ray{}).hit());
  const TriangleMesh box = fixtures::boxMesh({0, 0, 0}, {1, 1, 1});
  const std::vector<std::uint32_t> wrong(3, 0);
  EXPECT_THROW(RayCaster(box, wrong), InvalidArgument);
  TriangleMesh bad = box;
  bad.faces.push_back({0, 1, 99});
  EXPECT_THROW(RayCaster{bad}, InvalidArgument);
  TriangleMesh nan = box;
  nan.vertices.positions[0].x() = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(RayCaster{nan}, InvalidArgument);
  const RayCaster caster(box);
  std::vector<Ray> rays(4);
  std::vector<RayHit> hits(3);
  EXPECT_THROW(caster.cast(rays, hits), InvalidArgument);
}

TEST(RayCaster, MovesKeepTheScene) {
  RayCaster a(fixtures::boxMesh({0, 0, 0}, {1, 1, 1}));
  RayCaster b(std::move(a));
  EXPECT_TRUE(b.cast(Ray{{0.5f, 0.5f, -1.f}, {0, 0, 1}, 0.f, 10.f}).hit());
  RayCaster c(fixtures::boxMesh({5, 5, 5}, {6, 6, 6}));
  c = std::move(b);
  EXPECT_TRUE(c.cast(Ray{{0.5f, 0.5f, -1.f}, {0, 0, 1}, 0.f, 10.f}).hit());
}

}  // namespace
}  // namespace rescan::spatial
