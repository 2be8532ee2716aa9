// Point-module hot paths on a synthetic room: Poisson-disk levels, normal estimation, grid build, mesh
// sampling. The room (6 x 5 m floor, 2.5 m walls, a ceiling-less box with furniture boxes, about 100 m^2)
// is sampled uniformly at random, so 1 M points is about 1 cm mean spacing, like the dataset's GT scans.
#include <benchmark/benchmark.h>
#include <tbb/task_arena.h>

#include <string>

#include "engine/points/grid_index.h"
#include "engine/points/normals.h"
#include "engine/points/sampling.h"

namespace {

using rescan::TriangleMesh;
using rescan::Vec3f;

void addBox(TriangleMesh& m, const Vec3f& mn, const Vec3f& mx) {
  const auto base = static_cast<std::uint32_t>(m.vertices.size());
  for (int i = 0; i < 8; ++i)
    m.vertices.positions.emplace_back((i & 1) ? mx.x() : mn.x(), (i & 2) ? mx.y() : mn.y(), (i & 4) ? mx.z() : mn.z());
  const std::uint32_t f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                                  {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto& t : f) m.faces.push_back({base + t[0], base + t[1], base + t[2]});
}

TriangleMesh roomMesh() {
  TriangleMesh m;
  addBox(m, {0, -0.02f, 0}, {6, 0, 5});        // floor slab (the bottom counts as area too)
  addBox(m, {-0.02f, 0, 0}, {0, 2.5f, 5});     // walls
  addBox(m, {6, 0, 0}, {6.02f, 2.5f, 5});
  addBox(m, {0, 0, -0.02f}, {6, 2.5f, 0});
  addBox(m, {0, 0, 5}, {6, 2.5f, 5.02f});
  addBox(m, {2, 0, 2}, {3.2f, 0.75f, 2.8f});   // table, chairs, cabinet
  addBox(m, {1.4f, 0, 2.2f}, {1.8f, 0.9f, 2.6f});
  addBox(m, {3.4f, 0, 2.2f}, {3.8f, 0.9f, 2.6f});
  addBox(m, {5.2f, 0, 0.2f}, {5.8f, 1.8f, 1.4f});
  return m;
}

const rescan::PointCloud& roomCloud(std::size_t n) {
  static std::size_t cached_n = 0;
  static rescan::PointCloud cloud;
  if (cached_n != n) {
    const auto mesh = roomMesh();
    cloud = rescan::points::sampleMesh(mesh, {.density = static_cast<double>(n) / mesh.area(), .seed = 1});
    cloud.normals.clear();
    cached_n = n;
  }
  return cloud;
}

// Args: points, TBB threads (the arena size; 0 = TBB's default, every core).
void BM_BuildLevels(benchmark::State& state) {
  const auto& cloud = roomCloud(static_cast<std::size_t>(state.range(0)));
  const int threads = static_cast<int>(state.range(1));
  tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
  std::size_t sizes[4] = {};
  for (auto _ : state) {
    arena.execute([&] {
      auto levels = rescan::points::buildLevels(cloud, 7);
      for (int i = 0; i < 4; ++i) sizes[i] = levels.level[i].size();
      benchmark::DoNotOptimize(levels);
    });
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(cloud.size()));
  for (int i = 0; i < 4; ++i) state.counters["level" + std::to_string(i)] = static_cast<double>(sizes[i]);
}
BENCHMARK(BM_BuildLevels)->Args({1'000'000, 1})->Args({1'000'000, 2})->Args({1'000'000, 0})
    ->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_PoissonDisk1cm(benchmark::State& state) {
  const auto& cloud = roomCloud(static_cast<std::size_t>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(rescan::points::poissonDiskIndices(cloud, {.radius = 0.01f, .seed = 7}));
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(cloud.size()));
}
BENCHMARK(BM_PoissonDisk1cm)->Arg(1'000'000)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_EstimateNormals(benchmark::State& state) {
  auto cloud = roomCloud(static_cast<std::size_t>(state.range(0)));
  const int threads = static_cast<int>(state.range(1));
  tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
  for (auto _ : state) {
    arena.execute([&] {
      auto r = rescan::points::estimateNormals(cloud);
      benchmark::DoNotOptimize(r);
    });
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(cloud.size()));
}
BENCHMARK(BM_EstimateNormals)->Args({1'000'000, 1})->Args({1'000'000, 0})->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_GridIndexBuild(benchmark::State& state) {
  const auto& cloud = roomCloud(static_cast<std::size_t>(state.range(0)));
  for (auto _ : state) {
    rescan::points::GridIndex grid(cloud.positions, 0.025f);
    benchmark::DoNotOptimize(grid);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(cloud.size()));
}
BENCHMARK(BM_GridIndexBuild)->Arg(1'000'000)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_GridIndexKnn16(benchmark::State& state) {
  const auto& cloud = roomCloud(static_cast<std::size_t>(state.range(0)));
  const rescan::points::GridIndex grid(cloud.positions, 0.025f);
  std::vector<rescan::points::Neighbor> nb;
  std::size_t i = 0;
  for (auto _ : state) {
    grid.knn(cloud.positions[i], 16, 0.1f, nb);
    benchmark::DoNotOptimize(nb.data());
    i = (i + 7919) % cloud.size();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_GridIndexKnn16)->Arg(1'000'000);

// The nearest point of a query 1 cm off a surface point (the fusion ICP's and the coverage tests' query).
void BM_GridIndexNearest(benchmark::State& state) {
  const auto& cloud = roomCloud(static_cast<std::size_t>(state.range(0)));
  const rescan::points::GridIndex grid(cloud.positions, 0.025f);
  rescan::points::Neighbor nb;
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(grid.nearest(cloud.positions[i] + rescan::Vec3f(0.01f, 0.0f, 0.0f), 0.05f, nb));
    i = (i + 7919) % cloud.size();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_GridIndexNearest)->Arg(1'000'000);

// Nearest queries up to 4 cm (the colour evidence's, fusion's ICP's) against grids of several cell sizes:
// the answer is the same for every cell; range(1) is the cell in quarters of the query distance (0: the
// grid GridIndex::forNearest picks). Queries 1 cm off surface points, every 7919th point (a scattered order).
void BM_GridIndexNearestCell(benchmark::State& state) {
  const auto& cloud = roomCloud(static_cast<std::size_t>(state.range(0)));
  constexpr float kDist = 0.04f;
  const auto grid = state.range(1) == 0 ? rescan::points::GridIndex::forNearest(cloud.positions, kDist)
                                        : rescan::points::GridIndex(cloud.positions, kDist * static_cast<float>(state.range(1)) / 4.0f);
  rescan::points::Neighbor nb;
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(grid.nearest(cloud.positions[i] + rescan::Vec3f(0.01f, 0.0f, 0.0f), kDist, nb));
    i = (i + 7919) % cloud.size();
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["cell_cm"] = 100.0 * grid.cell();
}
BENCHMARK(BM_GridIndexNearestCell)->ArgsProduct({{160'000, 1'000'000}, {0, 2, 4, 6, 8, 12}});

// "Any point within 10 cm?" (the re-identification's coarse search) against "the nearest within 10 cm",
// on a dense surface (1 cm spacing: a 20 cm cell of the forNearest grid holds hundreds of points).
// range(1): 0 nearest, 1 anyWithin. Queries 1 cm off surface points, every 7919th point.
void BM_GridIndexAnyWithin(benchmark::State& state) {
  const auto& cloud = roomCloud(static_cast<std::size_t>(state.range(0)));
  constexpr float kDist = 0.10f;
  const auto grid = rescan::points::GridIndex::forNearest(cloud.positions, kDist);
  rescan::points::Neighbor nb;
  std::size_t i = 0;
  const bool any = state.range(1) == 1;
  for (auto _ : state) {
    const rescan::Vec3f q = cloud.positions[i] + rescan::Vec3f(0.01f, 0.0f, 0.0f);
    benchmark::DoNotOptimize(any ? grid.anyWithin(q, kDist) : grid.nearest(q, kDist, nb));
    i = (i + 7919) % cloud.size();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_GridIndexAnyWithin)->ArgsProduct({{160'000}, {0, 1}});

void BM_SampleMesh(benchmark::State& state) {
  const auto mesh = roomMesh();
  const double density = static_cast<double>(state.range(0)) / mesh.area();
  for (auto _ : state) benchmark::DoNotOptimize(rescan::points::sampleMesh(mesh, {.density = density}));
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_SampleMesh)->Arg(1'000'000)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
