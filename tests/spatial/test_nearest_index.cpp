// NearestIndex (Embree point queries) against brute force on random points.
#include "engine/spatial/nearest_index.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <limits>

#include "engine/core/error.h"
#include "engine/core/random.h"

namespace rescan::spatial {
namespace {

std::vector<Vec3f> randomPoints(std::size_t n, std::uint64_t seed, float lo, float hi) {
  Rng rng(seed);
  std::vector<Vec3f> p(n);
  for (auto& v : p) v = Vec3f(float(rng.uniform(lo, hi)), float(rng.uniform(lo, hi)), float(rng.uniform(lo, hi)));
  return p;
}

std::vector<Vec3f> randomNormals(std::size_t n, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<Vec3f> out(n);
  for (auto& v : out) {
    Vec3f d(float(rng.normal()), float(rng.normal()), float(rng.normal()));
    if (d.norm() < 1e-3f) d = Vec3f::UnitY();
    v = d.normalized();
  }
  return out;
}

NearestHit bruteForce(const std::vector<Vec3f>& pts, const std::vector<Vec3f>& nrm, const Vec3f& q, const Vec3f& qn,
                      float max_dist, float min_cos) {
  NearestHit best;
  float best_d2 = std::numeric_limits<float>::infinity();
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const float d2 = (pts[i] - q).squaredNorm();
    if (d2 > max_dist * max_dist) continue;
    if (!nrm.empty() && nrm[i].dot(qn) < min_cos) continue;
    if (d2 < best_d2) {
      best_d2 = d2;
      best.index = static_cast<std::int64_t>(i);
      best.distance = std::sqrt(d2);
    }
  }
  return best;
}

TEST(NearestIndex, MatchesBruteForce) {
  const auto pts = randomPoints(3000, 1, -1.f, 1.f);
  const auto queries = randomPoints(2000, 2, -1.2f, 1.2f);
  const NearestIndex index(pts);
  EXPECT_EQ(index.size(), 3000u);
  EXPECT_FALSE(index.hasNormals());
  for (const float r : {0.02f, 0.08f, 0.3f}) {
    const auto hits = index.nearest(queries, r);
    ASSERT_EQ(hits.size(), queries.size());
    std::size_t found = 0;
    for (std::size_t i = 0; i < queries.size(); ++i) {
      const NearestHit ref = bruteForce(pts, {}, queries[i], Vec3f::Zero(), r, -2.f);
      ASSERT_EQ(hits[i].index, ref.index) << "query " << i << " radius " << r;
      if (ref.hit()) {
        EXPECT_NEAR(hits[i].distance, ref.distance, 1e-6f);
        EXPECT_LE(hits[i].distance, r);
        ++found;
      } else {
        EXPECT_TRUE(std::isinf(hits[i].distance));
      }
    }
    EXPECT_GT(found, 0u);
  }
}

TEST(NearestIndex, NormalFilterFindsNearestCompatiblePoint) {
  const auto pts = randomPoints(3000, 3, -1.f, 1.f);
  const auto nrm = randomNormals(3000, 4);
  const auto queries = randomPoints(1500, 5, -1.f, 1.f);
  const auto qn = randomNormals(1500, 6);
  const NearestIndex index(pts, nrm);
  EXPECT_TRUE(index.hasNormals());
  const float min_cos = std::cos(70.f * 3.14159265f / 180.f);
  const auto hits = index.nearest(queries, qn, 0.15f, min_cos);
  std::size_t differs_from_plain = 0;
  const auto plain = index.nearest(queries, 0.15f);
  for (std::size_t i = 0; i < queries.size(); ++i) {
    const NearestHit ref = bruteForce(pts, nrm, queries[i], qn[i], 0.15f, min_cos);
    ASSERT_EQ(hits[i].index, ref.index) << "query " << i;
    if (hits[i].hit()) {
      EXPECT_GE(nrm[std::size_t(hits[i].index)].dot(qn[i]), min_cos);
    }
    differs_from_plain += plain[i].index != hits[i].index;
  }
  EXPECT_GT(differs_from_plain, 100u);  // the filter really changes answers
}

TEST(NearestIndex, TiesGoToTheLowestIndexAndDuplicatesAreKept) {
  const std::vector<Vec3f> pts = {Vec3f(1, 0, 0), Vec3f(-1, 0, 0), Vec3f(0, 1, 0), Vec3f(1, 0, 0)};
  const NearestIndex index(pts);
  const std::vector<Vec3f> q = {Vec3f::Zero(), Vec3f(1, 0, 0), Vec3f(5, 5, 5)};
  const auto hits = index.nearest(q, 1.5f);
  EXPECT_EQ(hits[0].index, 0);
  EXPECT_NEAR(hits[0].distance, 1.f, 1e-6f);
  EXPECT_EQ(hits[1].index, 0);
  EXPECT_EQ(hits[1].distance, 0.f);
  EXPECT_EQ(hits[2].index, -1);
  // Inclusive radius.
  EXPECT_EQ(index.nearest(std::vector<Vec3f>{Vec3f(0, 0, 0)}, 1.0f)[0].index, 0);
}

TEST(NearestIndex, SameAnswersOnAnyThreadCount) {
  const auto pts = randomPoints(20000, 7, -1.f, 1.f);
  const auto queries = randomPoints(20000, 8, -1.f, 1.f);
  const NearestIndex index(pts);
  std::vector<NearestHit> one;
  {
    const tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 1);
    one = index.nearest(queries, 0.05f);
  }
  const auto many = index.nearest(queries, 0.05f);
  ASSERT_EQ(one.size(), many.size());
  for (std::size_t i = 0; i < one.size(); ++i) {
    ASSERT_EQ(one[i].index, many[i].index);
    ASSERT_EQ(one[i].distance, many[i].distance);
  }
}

TEST(NearestIndex, BadInputAndEmptyIndex) {
  const std::vector<Vec3f> bad = {Vec3f(0, 0, 0), Vec3f(std::nanf(""), 0, 0)};
  EXPECT_THROW(NearestIndex{bad}, InvalidArgument);
  const std::vector<Vec3f> pts = {Vec3f(0, 0, 0), Vec3f(1, 0, 0)};
  const std::vector<Vec3f> one_normal = {Vec3f::UnitY()};
  EXPECT_THROW(NearestIndex(pts, one_normal), InvalidArgument);
  const NearestIndex index(pts);
  EXPECT_THROW((void)index.nearest(pts, -1.f), InvalidArgument);
  EXPECT_THROW((void)index.nearest(pts, std::numeric_limits<float>::infinity()), InvalidArgument);
  EXPECT_THROW((void)index.nearest(pts, std::nanf("")), InvalidArgument);
  EXPECT_THROW((void)index.nearest(pts, one_normal, 0.1f, 0.5f), InvalidArgument);
  // Non-finite queries miss.
  const auto h = index.nearest(bad, 0.1f);
  EXPECT_EQ(h[0].index, 0);
  EXPECT_EQ(h[1].index, -1);
  // Empty index.
  const NearestIndex empty{std::span<const Vec3f>{}};
  EXPECT_EQ(empty.size(), 0u);
  EXPECT_EQ(empty.nearest(pts, 1.f)[0].index, -1);
  // Moved index still answers.
  NearestIndex moved = NearestIndex(pts);
  EXPECT_EQ(moved.nearest(pts, 0.1f)[1].index, 1);
}

}  // namespace
}  // namespace rescan::spatial
