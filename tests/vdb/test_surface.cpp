// fitSurface: the mean surface of noisy oriented points, resampled uniformly; fallback when it fails.
#include "vdb/transfer/surface.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "engine/core/error.h"
#include "engine/core/random.h"
#include "engine/points/grid_index.h"

namespace rescan::vdb {
namespace {

// Points on a sphere (radius r, centre c) with outward normals; radial noise sigma.
PointCloud noisySphere(std::size_t n, float r, const Vec3f& c, float sigma, std::uint64_t seed) {
  Rng rng(seed);
  PointCloud pc;
  for (std::size_t i = 0; i < n; ++i) {
    Vec3f d(float(rng.normal()), float(rng.normal()), float(rng.normal()));
    if (d.norm() < 1e-4f) continue;
    d.normalize();
    pc.positions.push_back(c + d * (r + float(rng.normal(0.0, sigma))));
    pc.normals.push_back(d);
  }
  return pc;
}

double meanRadialError(const PointCloud& pc, float r, const Vec3f& c) {
  double s = 0;
  for (const auto& p : pc.positions) s += std::abs((p - c).norm() - r);
  return s / double(pc.size());
}

TEST(FitSurface, SphereIsSmoothedAndResampledUniformly) {
  const Vec3f c(0.2f, 0.5f, -0.1f);
  const float r = 0.25f;
  const PointCloud in = noisySphere(40000, r, c, 0.003f, 1);
  SurfaceParams p;
  const SurfaceResult res = fitSurface(in, p);
  ASSERT_TRUE(res.ok) << res.reason;
  EXPECT_GE(res.coverage, 0.98);
  EXPECT_GT(res.active_voxels, 0u);
  const PointCloud& s = res.surface;
  // Area 0.785 m^2 at 1 cm Poisson-disk spacing: roughly 0.6-0.9 points per cm^2.
  EXPECT_GT(s.size(), 4000u);
  EXPECT_LT(s.size(), 12000u);
  ASSERT_EQ(s.normals.size(), s.size());
  ASSERT_EQ(s.radius.size(), s.size());
  // The mean surface is closer to the true sphere than the noisy input.
  EXPECT_LT(meanRadialError(s, r, c), 0.6 * meanRadialError(in, r, c));
  EXPECT_LT(meanRadialError(s, r, c), 0.0015);
  for (std::size_t i = 0; i < s.size(); ++i) {
    EXPECT_NEAR(s.normals[i].norm(), 1.f, 1e-4f);
    ASSERT_GT(s.normals[i].dot((s.positions[i] - c).normalized()), 0.95f) << i;
  }
  // Uniform: no two points closer than the spacing, and every true surface point has one near.
  const points::GridIndex idx(s.positions, 0.02f);
  std::vector<points::Neighbor> nb;
  for (std::size_t i = 0; i < s.size(); i += 7) {
    idx.knn(s.positions[i], 2, 0.05f, nb);
    ASSERT_EQ(nb.size(), 2u);
    EXPECT_GE(std::sqrt(nb[1].dist2), p.spacing * 0.999f);
  }
  const PointCloud truth = noisySphere(2000, r, c, 0.f, 2);
  points::Neighbor one;
  std::size_t covered = 0;
  for (const auto& q : truth.positions) covered += idx.nearest(q, 0.015f, one) ? 1 : 0;
  EXPECT_GE(covered, 1980u);
}

TEST(FitSurface, ThinPlateSeenFromBothSidesKeepsBothSides) {
  // A 1.6 cm thick board: the two faces have opposite normals and must not cancel.
  PointCloud in;
  for (int i = 0; i < 60; ++i)
    for (int j = 0; j < 60; ++j) {
      const float x = -0.3f + 0.01f * float(i), z = -0.3f + 0.01f * float(j);
      in.positions.emplace_back(x, 0.508f, z);
      in.normals.emplace_back(0.f, 1.f, 0.f);
      in.positions.emplace_back(x, 0.492f, z);
      in.normals.emplace_back(0.f, -1.f, 0.f);
    }
  const SurfaceResult res = fitSurface(in);
  ASSERT_TRUE(res.ok) << res.reason;
  std::size_t top = 0, bottom = 0;
  for (std::size_t i = 0; i < res.surface.size(); ++i) {
    const auto& q = res.surface.positions[i];
    if (std::abs(q.y() - 0.508f) < 0.002f && res.surface.normals[i].y() > 0.99f) ++top;
    if (std::abs(q.y() - 0.492f) < 0.002f && res.surface.normals[i].y() < -0.99f) ++bottom;
  }
  EXPECT_GT(top, 0.4 * double(res.surface.size()));
  EXPECT_GT(bottom, 0.4 * double(res.surface.size()));
}

TEST(FitSurface, OpenBordersStayPutWhenRefittedAgainAndAgain) {
  // A 40 x 40 cm square patch at 1 cm: the border neither grows nor erodes by more than a few mm, even
  // when the output is fitted again five times (what fusion does to parts no new scan sees).
  PointCloud in;
  for (int i = 0; i <= 40; ++i)
    for (int j = 0; j <= 40; ++j) {
      in.positions.emplace_back(0.01f * float(i), 0.3f, 0.01f * float(j));
      in.normals.emplace_back(0.f, 1.f, 0.f);
    }
  PointCloud cur = in;
  for (int round = 0; round < 5; ++round) {
    const SurfaceResult res = fitSurface(cur);
    ASSERT_TRUE(res.ok) << res.reason;
    cur.positions = res.surface.positions;
    cur.normals = res.surface.normals;
    const Aabb b = boundsOf(cur.positions);
    EXPECT_NEAR(b.min.x(), 0.f, 0.006f) << round;
    EXPECT_NEAR(b.max.x(), 0.4f, 0.006f) << round;
    EXPECT_NEAR(b.min.z(), 0.f, 0.006f) << round;
    EXPECT_NEAR(b.max.z(), 0.4f, 0.006f) << round;
    EXPECT_NEAR(b.min.y(), 0.3f, 1e-4f);
    EXPECT_NEAR(b.max.y(), 0.3f, 1e-4f);
  }
}

TEST(FitSurface, DeterministicOnAnyThreadCount) {
  const PointCloud in = noisySphere(15000, 0.2f, Vec3f::Zero(), 0.002f, 3);
  SurfaceResult one;
  {
    const tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 1);
    one = fitSurface(in);
  }
  const SurfaceResult many = fitSurface(in);
  EXPECT_EQ(one.surface, many.surface);
  EXPECT_EQ(one.ok, many.ok);
}

TEST(FitSurface, FailedFitFallsBackToThePointsThemselves) {
  PointCloud in;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j) {
      in.positions.emplace_back(0.08f * float(i), 0.f, 0.08f * float(j));
      in.normals.emplace_back(0.f, 1.f, 0.f);
    }
  // Sparse points (8 cm apart) still give small patches around every point: never less than the input.
  const SurfaceResult sparse = fitSurface(in);
  EXPECT_GE(sparse.surface.size(), in.size());
  EXPECT_DOUBLE_EQ(sparse.coverage, 1.0);
  // A refused fit (voxel budget) returns the Poisson-disk resampling of the input with its normals.
  SurfaceParams p;
  p.max_voxels = 10;
  const SurfaceResult res = fitSurface(in, p);
  EXPECT_FALSE(res.ok);
  EXPECT_FALSE(res.reason.empty());
  EXPECT_EQ(res.surface.positions, in.positions);  // 8 cm apart: Poisson-disk at 1 cm keeps every point
  EXPECT_EQ(res.surface.normals, in.normals);
  EXPECT_DOUBLE_EQ(res.coverage, 1.0);
}

TEST(FitSurface, PointCapIsHonoured) {
  const PointCloud in = noisySphere(30000, 0.3f, Vec3f::Zero(), 0.001f, 4);
  SurfaceParams p;
  p.max_points = 2000;
  p.min_coverage = 0.5;
  const SurfaceResult res = fitSurface(in, p);
  EXPECT_LE(res.surface.size(), 2000u);
  EXPECT_GT(res.surface.size(), 1000u);
  EXPECT_GT(res.spacing, p.spacing);
}

// Colour i encodes input point i (24 bits), so an output colour names the point it came from.
Rgb colourOf(std::size_t i) {
  return {static_cast<std::uint8_t>(i & 0xff), static_cast<std::uint8_t>((i >> 8) & 0xff), static_cast<std::uint8_t>((i >> 16) & 0xff)};
}
std::size_t indexOf(const Rgb& c) { return std::size_t(c[0]) | (std::size_t(c[1]) << 8) | (std::size_t(c[2]) << 16); }

TEST(FitSurface, ColoursFollowTheirSourcePointsAndNeverTheGeometry) {
  const PointCloud plain = noisySphere(20000, 0.25f, Vec3f(0.1f, 0.4f, 0.f), 0.003f, 7);
  PointCloud coloured = plain;
  for (std::size_t i = 0; i < coloured.size(); ++i) coloured.colors.push_back(colourOf(i));
  const SurfaceResult a = fitSurface(plain), b = fitSurface(coloured);
  ASSERT_TRUE(a.ok);
  ASSERT_TRUE(b.ok);
  EXPECT_FALSE(a.surface.hasColors());
  // The geometry is bit for bit the same with or without colours.
  EXPECT_EQ(a.surface.positions, b.surface.positions);
  EXPECT_EQ(a.surface.normals, b.surface.normals);
  EXPECT_EQ(a.surface.radius, b.surface.radius);
  EXPECT_EQ(a.coverage, b.coverage);
  ASSERT_EQ(b.surface.colors.size(), b.surface.size());
  // Each sample is its source point moved onto the mean surface: millimetres for 3 mm noise, where a
  // wrong point of this sphere would be tens of centimetres away on average.
  double worst = 0.0;
  std::vector<std::uint8_t> used(plain.size(), 0);
  for (std::size_t k = 0; k < b.surface.size(); ++k) {
    const std::size_t src = indexOf(b.surface.colors[k]);
    ASSERT_LT(src, plain.size());
    EXPECT_FALSE(used[src]) << "input point " << src << " used twice";
    used[src] = 1;
    worst = std::max(worst, double((b.surface.positions[k] - plain.positions[src]).norm()));
  }
  EXPECT_LT(worst, 0.015);

  // The fallback keeps its chosen input points' colours exactly.
  PointCloud grid;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j) {
      grid.positions.emplace_back(0.08f * float(i), 0.f, 0.08f * float(j));
      grid.normals.emplace_back(0.f, 1.f, 0.f);
      grid.colors.push_back(colourOf(std::size_t(10 * i + j)));
    }
  SurfaceParams p;
  p.max_voxels = 10;
  const SurfaceResult f = fitSurface(grid, p);
  ASSERT_FALSE(f.ok);
  EXPECT_EQ(f.surface.colors, grid.colors);
}

TEST(FitSurface, BadInputThrows) {
  EXPECT_THROW(fitSurface(PointCloud{}), InvalidArgument);
  PointCloud no_normals;
  no_normals.positions = {Vec3f::Zero()};
  EXPECT_THROW(fitSurface(no_normals), InvalidArgument);
  PointCloud zero = no_normals;
  zero.normals = {Vec3f::Zero()};
  EXPECT_THROW(fitSurface(zero), InvalidArgument);
  PointCloud nan = no_normals;
  nan.normals = {Vec3f::UnitY()};
  nan.positions[0].x() = std::nanf("");
  EXPECT_THROW(fitSurface(nan), InvalidArgument);
  PointCloud ok = no_normals;
  ok.normals = {Vec3f::UnitY()};
  SurfaceParams bad;
  bad.voxel = 0.f;
  EXPECT_THROW(fitSurface(ok, bad), InvalidArgument);
  bad = {};
  bad.min_coverage = 2.0;
  EXPECT_THROW(fitSurface(ok, bad), InvalidArgument);
  // A single point is valid input: the fit fails or not, but the result is never empty.
  EXPECT_FALSE(fitSurface(ok).surface.empty());
}

}  // namespace
}  // namespace rescan::vdb
