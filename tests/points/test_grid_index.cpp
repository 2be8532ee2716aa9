#include "engine/points/grid_index.h"

#include <gtest/gtest.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <limits>
#include <vector>

#include "engine/core/error.h"
#include "engine/core/random.h"
#include "tests/points/thread_helpers.h"
#include "tests/support/fixtures.h"

namespace rescan::points {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

std::vector<Neighbor> bruteRadius(const std::vector<Vec3f>& pts, const Vec3f& q, float r) {
  std::vector<Neighbor> out;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const float d2 = (pts[i] - q).squaredNorm();
    if (d2 <= r * r) out.push_back({static_cast<std::uint32_t>(i), d2});
  }
  std::sort(out.begin(), out.end(), closer);
  return out;
}

std::vector<Neighbor> bruteKnn(const std::vector<Vec3f>& pts, const Vec3f& q, std::size_t k, float max_dist) {
  auto all = bruteRadius(pts, q, max_dist);
  if (all.size() > k) all.resize(k);
  return all;
}

void expectSame(const std::vector<Neighbor>& got, const std::vector<Neighbor>& want, const char* what) {
  ASSERT_EQ(got.size(), want.size()) << what << (want.empty() ? "" : " first wanted d2 " + std::to_string(want[0].dist2));
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].index, want[i].index) << what << " at " << i;
    EXPECT_EQ(got[i].dist2, want[i].dist2) << what << " at " << i;
  }
}

std::vector<Vec3f> queries(std::size_t n, std::uint64_t seed, float lo, float hi) {
  Rng rng(seed);
  std::vector<Vec3f> q;
  for (std::size_t i = 0; i < n; ++i) q.emplace_back(rng.uniform(lo, hi), rng.uniform(lo, hi), rng.uniform(lo, hi));
  return q;
}

TEST(GridIndex, RadiusMatchesBruteForce) {
  const auto cloud = fixtures::randomCloud(3000, 7, -1.f, 1.f);
  const GridIndex grid(cloud.positions, 0.1f);
  EXPECT_EQ(grid.size(), cloud.size());
  EXPECT_GT(grid.cellCount(), 100u);
  std::vector<Neighbor> got;
  for (const auto& q : queries(150, 11, -1.3f, 1.3f)) {
    for (float r : {0.f, 0.03f, 0.1f, 0.25f, 0.7f, kInf}) {
      grid.radius(q, r, got);
      const auto want = bruteRadius(cloud.positions, q, r);
      expectSame(got, want, "radius");
      // The unsorted query finds the same points, in an order that is the same on every call.
      grid.radiusUnsorted(q, r, got);
      std::vector<Neighbor> again;
      grid.radiusUnsorted(q, r, again);
      ASSERT_EQ(got.size(), again.size());
      for (std::size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i].index, again[i].index);
      std::sort(got.begin(), got.end(), closer);
      expectSame(got, want, "radiusUnsorted");
    }
  }
}

TEST(GridIndex, KnnAndNearestMatchBruteForce) {
  const auto cloud = fixtures::randomCloud(3000, 8, -1.f, 1.f);
  const GridIndex grid(cloud.positions, 0.05f);
  std::vector<Neighbor> got;
  for (const auto& q : queries(150, 12, -1.5f, 1.5f)) {
    for (std::size_t k : {1u, 4u, 16u, 100u, 5000u}) {
      for (float d : {0.02f, 0.1f, 0.5f, kInf}) {
        grid.knn(q, k, d, got);
        expectSame(got, bruteKnn(cloud.positions, q, k, d), "knn");
      }
    }
    Neighbor nn;
    const auto want = bruteKnn(cloud.positions, q, 1, 0.2f);
    ASSERT_EQ(grid.nearest(q, 0.2f, nn), !want.empty());
    if (!want.empty()) {
      EXPECT_EQ(nn.index, want[0].index);
      EXPECT_EQ(nn.dist2, want[0].dist2);
    }
  }
  // From far outside the grid with no distance limit, knn still finds the k nearest.
  grid.knn(Vec3f(50.f, -30.f, 10.f), 7, kInf, got);
  expectSame(got, bruteKnn(cloud.positions, Vec3f(50.f, -30.f, 10.f), 7, kInf), "far knn");
}

TEST(GridIndex, AnyWithinMatchesBruteForceAndNearest) {
  const auto cloud = fixtures::randomCloud(3000, 9, -1.f, 1.f);
  for (const GridIndex& grid : {GridIndex(cloud.positions, 0.05f), GridIndex::forNearest(cloud.positions, 0.1f)}) {
    for (const auto& q : queries(300, 13, -1.5f, 1.5f)) {
      for (float d : {0.f, 0.01f, 0.03f, 0.1f, 0.4f, kInf}) {
        Neighbor nn;
        const bool want = !bruteRadius(cloud.positions, q, d).empty();
        ASSERT_EQ(grid.anyWithin(q, d), want) << "radius " << d;
        ASSERT_EQ(grid.nearest(q, d, nn), want) << "radius " << d;
      }
    }
    EXPECT_FALSE(grid.anyWithin(Vec3f(50.f, 0.f, 0.f), 1.f));
    EXPECT_TRUE(grid.anyWithin(cloud.positions[17], 0.f));  // a point is within 0 of itself
    EXPECT_THROW(grid.anyWithin(Vec3f(0.f, 0.f, 0.f), -1.f), InvalidArgument);
  }
  EXPECT_FALSE(GridIndex(std::vector<Vec3f>{}, 0.1f).anyWithin(Vec3f::Zero(), kInf));
}

// forRadius on a dense surface (a 2 mm grid on a plane: a 5 cm cell would hold ~600 points) picks a finer
// cell and answers exactly as the plain index does; on a sparse cloud it keeps the radius as the cell.
TEST(GridIndex, ForRadiusRefinesTheCellOfADenseSurfaceAndAnswersTheSame) {
  std::vector<Vec3f> plane;
  for (int i = 0; i < 150; ++i)
    for (int j = 0; j < 150; ++j) plane.emplace_back(0.002f * float(i), 0.0005f * float((i * 7 + j * 3) % 5), 0.002f * float(j));
  const GridIndex plain(plane, 0.05f);
  const GridIndex fine = GridIndex::forRadius(plane, 0.05f);
  EXPECT_FLOAT_EQ(fine.cell(), 0.0125f);  // the finest allowed, a quarter of the radius
  const auto occupancy = [](const GridIndex& g) { return double(g.size()) / double(g.cellCount()); };
  EXPECT_LT(occupancy(fine), occupancy(plain) / 10.0);
  std::vector<Neighbor> a, b;
  for (const auto& q : queries(200, 31, -0.05f, 0.35f)) {
    for (float d : {0.003f, 0.02f, 0.05f}) {
      plain.radius(q, d, a);
      fine.radius(q, d, b);
      expectSame(b, a, "radius");
      plain.knn(q, 9, d, a);
      fine.knn(q, 9, d, b);
      expectSame(b, a, "knn");
      Neighbor na, nb;
      ASSERT_EQ(plain.nearest(q, d, na), fine.nearest(q, d, nb));
      EXPECT_EQ(na.index, nb.index);
    }
  }
  // The same dense plane with one point 30 km away: a finer grid would exceed the cell keys, so the
  // coarse one is kept (no throw), with the same answers.
  std::vector<Vec3f> far = plane;
  far.emplace_back(30000.f, 0.f, 0.f);
  const GridIndex far_index = GridIndex::forRadius(far, 0.05f);
  EXPECT_EQ(far_index.cell(), 0.05f);
  far_index.knn(Vec3f(0.1f, 0.f, 0.1f), 9, 0.05f, b);
  GridIndex(far, 0.05f).knn(Vec3f(0.1f, 0.f, 0.1f), 9, 0.05f, a);
  expectSame(b, a, "knn beside a far outlier");
  const auto sparse = fixtures::randomCloud(500, 3, -1.f, 1.f);
  EXPECT_EQ(GridIndex::forRadius(sparse.positions, 0.05f).cell(), 0.05f);
  EXPECT_THROW(GridIndex::forRadius(sparse.positions, 0.05f, 0.0), InvalidArgument);
  EXPECT_THROW(GridIndex::forRadius(sparse.positions, -1.f), InvalidArgument);
}

// forNearest: on a sparse cloud the cell is twice the query distance (a query's box then meets 8 cells, not
// 27), on a dense surface it is refined as forRadius does; nearest, knn and the sorted radius answer
// exactly as a plain index at the query distance does, ties included.
TEST(GridIndex, ForNearestHasCellsOfTwiceTheDistanceAndAnswersTheSame) {
  auto sparse = fixtures::randomCloud(2000, 5, -1.f, 1.f).positions;
  for (int i = 0; i < 50; ++i) sparse.push_back(sparse[static_cast<std::size_t>(i) * 7]);  // duplicates: ties by index
  const GridIndex wide = GridIndex::forNearest(sparse, 0.05f);
  EXPECT_FLOAT_EQ(wide.cell(), 0.10f);
  std::vector<Vec3f> plane;
  for (int i = 0; i < 150; ++i)
    for (int j = 0; j < 150; ++j) plane.emplace_back(0.002f * float(i), 0.0005f * float((i * 7 + j * 3) % 5), 0.002f * float(j));
  EXPECT_LT(GridIndex::forNearest(plane, 0.05f).cell(), 0.05f);
  const struct { const std::vector<Vec3f>* pts; float lo, hi; } cases[] = {{&sparse, -1.05f, 1.05f}, {&plane, -0.05f, 0.35f}};
  for (const auto& c : cases) {
    const GridIndex plain(*c.pts, 0.05f);
    const GridIndex near = GridIndex::forNearest(*c.pts, 0.05f);
    std::vector<Neighbor> a, b;
    for (const auto& q : queries(300, 37, c.lo, c.hi)) {
      for (float d : {0.004f, 0.02f, 0.05f}) {
        Neighbor na, nb;
        ASSERT_EQ(plain.nearest(q, d, na), near.nearest(q, d, nb));
        EXPECT_EQ(na.index, nb.index);
        EXPECT_EQ(na.dist2, nb.dist2);
        plain.knn(q, 5, d, a);
        near.knn(q, 5, d, b);
        expectSame(b, a, "knn");
        plain.radius(q, d, a);
        near.radius(q, d, b);
        expectSame(b, a, "radius");
      }
    }
  }
  EXPECT_THROW(GridIndex::forNearest(sparse, -1.f), InvalidArgument);
}

TEST(GridIndex, TiesAndDuplicatesBreakByIndex) {
  // Six points at distance 1 from the origin on the axes, each duplicated, plus the origin twice.
  std::vector<Vec3f> pts;
  const Vec3f dirs[6] = {Vec3f::UnitX(), -Vec3f::UnitX(), Vec3f::UnitY(), -Vec3f::UnitY(), Vec3f::UnitZ(), -Vec3f::UnitZ()};
  for (int rep = 0; rep < 2; ++rep)
    for (const auto& d : dirs) pts.push_back(d);
  pts.push_back(Vec3f::Zero());
  pts.push_back(Vec3f::Zero());
  const GridIndex grid(pts, 0.3f);
  std::vector<Neighbor> got;
  grid.knn(Vec3f::Zero(), 5, 2.f, got);
  ASSERT_EQ(got.size(), 5u);
  EXPECT_EQ(got[0].index, 12u);
  EXPECT_EQ(got[1].index, 13u);
  EXPECT_EQ(got[2].index, 0u);
  EXPECT_EQ(got[3].index, 1u);
  EXPECT_EQ(got[4].index, 2u);
  grid.radius(Vec3f::Zero(), 1.f, got);  // inclusive: every point
  ASSERT_EQ(got.size(), 14u);
  for (std::size_t i = 2; i < got.size(); ++i) EXPECT_EQ(got[i].index, i - 2);
  Neighbor nn;
  // Equidistant (d2 = 0.5 exactly) from +X, +Y and the origin, each twice: the lowest index wins.
  ASSERT_TRUE(grid.nearest(Vec3f(0.5f, 0.5f, 0.f), kInf, nn));
  EXPECT_EQ(nn.index, 0u);
  EXPECT_EQ(nn.dist2, 0.5f);
  ASSERT_TRUE(grid.nearest(Vec3f(0.f, 0.5f, 0.5f), kInf, nn));
  EXPECT_EQ(nn.index, 2u);
  ASSERT_TRUE(grid.nearest(Vec3f(2.f, 0.f, 0.f), kInf, nn));
  EXPECT_EQ(nn.index, 0u);
}

TEST(GridIndex, EmptyInput) {
  const GridIndex grid(std::span<const Vec3f>{}, 0.1f);
  EXPECT_EQ(grid.size(), 0u);
  std::vector<Neighbor> got{{1, 1.f}};
  grid.radius(Vec3f::Zero(), 1.f, got);
  EXPECT_TRUE(got.empty());
  grid.knn(Vec3f::Zero(), 3, kInf, got);
  EXPECT_TRUE(got.empty());
  Neighbor nn;
  EXPECT_FALSE(grid.nearest(Vec3f::Zero(), kInf, nn));
}

TEST(GridIndex, FarApartPoints) {
  // 10 km apart at 1 cm cells: 10^6 cells per axis, within the 2^21 limit; queries stay cheap.
  const std::vector<Vec3f> pts = {Vec3f(0, 0, 0), Vec3f(10000.f, 0, 0), Vec3f(0, 0, 10000.f), Vec3f(0.005f, 0, 0)};
  const GridIndex grid(pts, 0.01f);
  std::vector<Neighbor> got;
  grid.knn(Vec3f(5000.f, 0, 0), 2, kInf, got);  // 4999.995 m to point 3, then a tie at 5000 m: index 0
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].index, 3u);
  EXPECT_EQ(got[1].index, 0u);
  grid.knn(Vec3f(1000.f, 0, 9500.f), 1, kInf, got);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].index, 2u);
  grid.radius(Vec3f(0, 0, 0), 0.01f, got);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[1].index, 3u);
  grid.radius(Vec3f(0, 0, 0), kInf, got);
  EXPECT_EQ(got.size(), 4u);
}

TEST(GridIndex, RejectsBadInput) {
  const std::vector<Vec3f> pts = {Vec3f(0, 0, 0), Vec3f(1, 1, 1)};
  EXPECT_THROW(GridIndex(pts, 0.f), InvalidArgument);
  EXPECT_THROW(GridIndex(pts, -1.f), InvalidArgument);
  EXPECT_THROW(GridIndex(pts, std::numeric_limits<float>::quiet_NaN()), InvalidArgument);
  EXPECT_THROW(GridIndex(pts, kInf), InvalidArgument);
  // An absurd extent for the cell size is rejected, not overflowed.
  const std::vector<Vec3f> huge = {Vec3f(0, 0, 0), Vec3f(1e8f, 0, 0)};
  EXPECT_THROW(GridIndex(huge, 0.01f), InvalidArgument);
  const std::vector<Vec3f> nan = {Vec3f(0, 0, 0), Vec3f(std::numeric_limits<float>::quiet_NaN(), 0, 0)};
  EXPECT_THROW(GridIndex(nan, 0.1f), InvalidArgument);
  const GridIndex grid(pts, 0.5f);
  std::vector<Neighbor> got;
  EXPECT_THROW(grid.radius(Vec3f::Zero(), -1.f, got), InvalidArgument);
  EXPECT_THROW(grid.knn(Vec3f(kInf, 0, 0), 1, 1.f, got), InvalidArgument);
}

TEST(GridIndex, ConcurrentQueriesMatchSequential) {
  const auto cloud = fixtures::randomCloud(20000, 9, 0.f, 2.f);
  const GridIndex grid(cloud.positions, 0.05f);
  const auto qs = queries(4000, 13, 0.f, 2.f);
  std::vector<std::vector<Neighbor>> seq(qs.size()), par(qs.size());
  for (std::size_t i = 0; i < qs.size(); ++i) grid.knn(qs[i], 10, 0.2f, seq[i]);
  testing::withThreads(4, [&] {
    tbb::parallel_for(std::size_t{0}, qs.size(), [&](std::size_t i) { grid.knn(qs[i], 10, 0.2f, par[i]); });
  });
  for (std::size_t i = 0; i < qs.size(); ++i) expectSame(par[i], seq[i], "parallel knn");
}

}  // namespace
}  // namespace rescan::points
