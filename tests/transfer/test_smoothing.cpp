// smoothLabels: alpha-expansion on a Potts k-NN energy removes planted label noise, keeps true
// boundaries, follows creases, never raises the energy, and is deterministic.
#include "engine/transfer/smoothing.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>

#include "engine/core/error.h"
#include "engine/core/random.h"

namespace rescan::transfer {
namespace {

// A flat grid on y = 0 (spacing s, nx x nz points), normals +Y.
PointCloud grid(int nx, int nz, float s) {
  PointCloud pc;
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < nz; ++j) {
      pc.positions.emplace_back(s * float(i), 0.f, s * float(j));
      pc.normals.emplace_back(0.f, 1.f, 0.f);
    }
  return pc;
}

void expectNonIncreasing(const SmoothResult& r) {
  EXPECT_LE(r.energy_after, r.energy_before + 1e-9);
  double prev = r.energy_before;
  for (const double e : r.energy_trace) {
    EXPECT_LE(e, prev + 1e-9);
    prev = e;
  }
  if (!r.energy_trace.empty()) {
    EXPECT_NEAR(r.energy_trace.back(), r.energy_after, 1e-6 * std::max(1.0, r.energy_after));
  }
}

TEST(SmoothLabels, RemovesPlantedNoiseAndKeepsTheTrueBoundary) {
  const int nx = 50, nz = 40;
  const PointCloud pc = grid(nx, nz, 0.02f);
  std::vector<std::int32_t> truth(pc.size()), noisy(pc.size());
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < nz; ++j) truth[std::size_t(i * nz + j)] = i < nx / 2 ? 3 : 8;
  noisy = truth;
  Rng rng(5);
  std::vector<std::size_t> planted;
  for (std::size_t k = 0; k < pc.size(); ++k)
    if (rng.uniform() < 0.04) {
      noisy[k] = rng.uniform() < 0.5 ? (truth[k] == 3 ? 8 : 3) : kNoInstance;
      planted.push_back(k);
    }
  ASSERT_GT(planted.size(), 40u);
  const SmoothResult r = smoothLabels(pc, noisy, {});
  expectNonIncreasing(r);
  EXPECT_LT(r.energy_after, r.energy_before);
  EXPECT_GT(r.expansions, 0u);
  EXPECT_EQ(r.label_count, 3u);
  EXPECT_GT(r.edges, pc.size() * 3);
  std::size_t wrong = 0;
  for (std::size_t k = 0; k < pc.size(); ++k) wrong += r.labels[k] != truth[k];
  EXPECT_EQ(wrong, 0u);  // isolated wrong labels disappear; the straight boundary stays where it was
  EXPECT_EQ(r.changed, planted.size());
}

TEST(SmoothLabels, BoundaryFollowsTheCrease) {
  // Floor (y = 0, normal +Y) meets a wall (x = 0, normal +X). The transferred labels put the wall's label
  // on the two floor columns next to the wall (a misplaced boundary, weak confidence); the edges across the
  // crease cost nothing (n.n' = 0), so the boundary moves onto it.
  PointCloud pc;
  std::vector<std::int32_t> labels, truth;
  std::vector<float> conf;
  const float s = 0.02f;
  for (int i = 1; i <= 30; ++i)
    for (int j = 0; j < 30; ++j) {
      pc.positions.emplace_back(s * float(i), 0.f, s * float(j));
      pc.normals.emplace_back(0.f, 1.f, 0.f);
      truth.push_back(2);
      labels.push_back(i <= 2 ? 1 : 2);
      conf.push_back(i <= 2 ? 0.5f : 1.f);
    }
  for (int i = 1; i <= 30; ++i)
    for (int j = 0; j < 30; ++j) {
      pc.positions.emplace_back(0.f, s * float(i), s * float(j));
      pc.normals.emplace_back(1.f, 0.f, 0.f);
      truth.push_back(1);
      labels.push_back(1);
      conf.push_back(1.f);
    }
  const SmoothResult r = smoothLabels(pc, labels, conf);
  expectNonIncreasing(r);
  EXPECT_EQ(r.labels, truth);
}

// Brute-force reference on a tiny problem: the same k-NN graph and energy, every labelling enumerated.
TEST(SmoothLabels, EnergyMatchesDefinitionAndIsWithinTheExpansionBound) {
  PointCloud pc;
  Rng rng(11);
  for (int i = 0; i < 8; ++i) {
    pc.positions.emplace_back(0.01f * float(i), 0.002f * float(rng.uniform()), 0.f);
    Vec3f n(float(rng.uniform(-0.3, 0.3)), 1.f, float(rng.uniform(-0.3, 0.3)));
    pc.normals.push_back(n.normalized());
  }
  const std::vector<std::int32_t> labels = {4, 4, 9, 4, 9, 9, 20, 9};
  const std::vector<float> conf = {1.f, 0.2f, 0.6f, 1.f, 0.1f, 0.9f, 0.3f, 1.f};
  SmoothParams p;
  p.k = 2;
  p.radius = 0.05f;
  p.data_cost = 12.0;
  p.normal_exponent = 2;
  // Edges: each point's 2 nearest others (ties by index), symmetrised.
  std::vector<std::pair<int, int>> edges;
  for (int i = 0; i < 8; ++i) {
    std::vector<std::pair<float, int>> d;
    for (int j = 0; j < 8; ++j)
      if (j != i) d.emplace_back((pc.positions[std::size_t(i)] - pc.positions[std::size_t(j)]).squaredNorm(), j);
    std::sort(d.begin(), d.end());
    for (int t = 0; t < 2; ++t) edges.emplace_back(std::min(i, d[std::size_t(t)].second), std::max(i, d[std::size_t(t)].second));
  }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  auto energy = [&](const std::vector<std::int32_t>& L) {
    double e = 0;
    for (std::size_t i = 0; i < 8; ++i) e += L[i] != labels[i] ? p.data_cost * conf[i] : 0.0;
    for (const auto& [a, b] : edges) {
      const double dot = std::max(0.f, pc.normals[std::size_t(a)].dot(pc.normals[std::size_t(b)]));
      if (L[std::size_t(a)] != L[std::size_t(b)]) e += p.potts_weight * std::pow(std::min(1.0, dot), 2);
    }
    return e;
  };
  const std::int32_t set[3] = {4, 9, 20};
  double best = 1e300;
  std::vector<std::int32_t> L(8);
  for (int code = 0; code < 6561; ++code) {
    int c = code;
    for (std::size_t i = 0; i < 8; ++i, c /= 3) L[i] = set[c % 3];
    best = std::min(best, energy(L));
  }
  const SmoothResult r = smoothLabels(pc, labels, conf, p);
  EXPECT_EQ(r.edges, edges.size());
  EXPECT_NEAR(r.energy_before, energy(labels), 1e-9);
  EXPECT_NEAR(r.energy_after, energy(r.labels), 1e-9);
  expectNonIncreasing(r);
  EXPECT_GE(r.energy_after, best - 1e-9);
  EXPECT_LE(r.energy_after, 2.0 * best + 1e-9);  // alpha-expansion's Potts bound
}

TEST(SmoothLabels, DeterministicOnAnyThreadCountAndBoundedSweeps) {
  const PointCloud pc = grid(80, 60, 0.015f);
  std::vector<std::int32_t> labels(pc.size());
  Rng rng(3);
  for (auto& l : labels) l = static_cast<std::int32_t>(rng.index(6)) - 1;  // heavy noise, labels -1..4
  SmoothParams p;
  p.sweeps = 3;
  SmoothResult one;
  {
    const tbb::global_control gc(tbb::global_control::max_allowed_parallelism, 1);
    one = smoothLabels(pc, labels, {}, p);
  }
  const SmoothResult many = smoothLabels(pc, labels, {}, p);
  EXPECT_EQ(one.labels, many.labels);
  EXPECT_EQ(one.energy_after, many.energy_after);
  EXPECT_LE(one.iterations, 3);
  expectNonIncreasing(one);
  p.sweeps = 0;
  const SmoothResult none = smoothLabels(pc, labels, {}, p);
  EXPECT_EQ(none.labels, labels);
  EXPECT_EQ(none.energy_after, none.energy_before);
}

TEST(SmoothLabels, TheSearchGridsCellChangesNothing) {
  // The k-NN graph's grid cell (SmoothParams::index_cell) is a speed setting: the same neighbours, so the
  // same labels and energies, for cells from under a point spacing to the radius.
  const PointCloud pc = grid(60, 50, 0.012f);
  std::vector<std::int32_t> labels(pc.size());
  Rng rng(5);
  for (auto& l : labels) l = static_cast<std::int32_t>(rng.index(5)) - 1;
  const SmoothResult ref = smoothLabels(pc, labels, {}, SmoothParams{});
  for (const float cell : {0.008f, 0.02f, 0.036f, 0.2f}) {
    SmoothParams p;
    p.index_cell = cell;
    const SmoothResult r = smoothLabels(pc, labels, {}, p);
    EXPECT_EQ(r.labels, ref.labels) << "cell " << cell;
    EXPECT_EQ(r.edges, ref.edges) << "cell " << cell;
    EXPECT_EQ(r.energy_after, ref.energy_after) << "cell " << cell;
  }
}

TEST(SmoothLabels, WithoutNormalsAndWithIsolatedPoints) {
  PointCloud pc = grid(10, 10, 0.02f);
  pc.normals.clear();
  pc.positions.emplace_back(5.f, 5.f, 5.f);  // no neighbour: keeps its label whatever it is
  std::vector<std::int32_t> labels(pc.size(), 1);
  labels[44] = 2;
  labels.back() = 7;
  const SmoothResult r = smoothLabels(pc, labels, {});
  EXPECT_EQ(r.labels[44], 1);
  EXPECT_EQ(r.labels.back(), 7);
}

TEST(SmoothLabels, BadInputThrows) {
  const PointCloud pc = grid(3, 3, 0.02f);
  const std::vector<std::int32_t> labels(pc.size(), 1);
  EXPECT_THROW(smoothLabels(pc, std::vector<std::int32_t>(3, 1), {}), InvalidArgument);
  EXPECT_THROW(smoothLabels(pc, labels, std::vector<float>(2, 1.f)), InvalidArgument);
  EXPECT_THROW(smoothLabels(pc, labels, std::vector<float>(pc.size(), -1.f)), InvalidArgument);
  EXPECT_THROW(smoothLabels(PointCloud{}, {}, {}), InvalidArgument);
  SmoothParams bad;
  bad.k = 0;
  EXPECT_THROW(smoothLabels(pc, labels, {}, bad), InvalidArgument);
  bad = {};
  bad.radius = -1.f;
  EXPECT_THROW(smoothLabels(pc, labels, {}, bad), InvalidArgument);
  bad = {};
  bad.expansion_hops = 0;
  EXPECT_THROW(smoothLabels(pc, labels, {}, bad), InvalidArgument);
  PointCloud nan = pc;
  nan.positions[0].x() = std::nanf("");
  EXPECT_THROW(smoothLabels(nan, labels, {}), InvalidArgument);
}

}  // namespace
}  // namespace rescan::transfer
