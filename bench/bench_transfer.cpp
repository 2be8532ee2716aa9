// Segmentation transfer hot paths on a synthetic room (6 x 5 m, walls, furniture boxes): Embree label
// transfer and graph-cut smoothing on an N-point scan (500 k is about 1 cm spacing on the room's 100 m^2),
// and geometry fusion of one object (ICP + mean surface + resampling). Rates in points per second.
#include <benchmark/benchmark.h>

#include <string>

#include "engine/core/random.h"
#include "engine/points/sampling.h"
#include "engine/transfer/fusion.h"
#include "engine/transfer/model_update.h"
#include "engine/transfer/smoothing.h"
#include "engine/transfer/transfer.h"

namespace {

using namespace rescan;

TriangleMesh boxMesh(const Vec3f& mn, const Vec3f& mx) {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices.positions.emplace_back((i & 1) ? mx.x() : mn.x(), (i & 2) ? mx.y() : mn.y(), (i & 4) ? mx.z() : mn.z());
  const std::uint32_t f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                                  {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto& t : f) m.faces.push_back({t[0], t[1], t[2]});
  return m;
}

struct Part {
  Vec3f mn, mx;
  std::int32_t cls;
};
const Part kParts[] = {
    {{0, -0.02f, 0}, {6, 0, 5}, 2},         {{-0.02f, 0, 0}, {0, 2.5f, 5}, 1},      {{6, 0, 0}, {6.02f, 2.5f, 5}, 1},
    {{0, 0, -0.02f}, {6, 2.5f, 0}, 1},      {{0, 0, 5}, {6, 2.5f, 5.02f}, 1},       {{2, 0, 2}, {3.2f, 0.75f, 2.8f}, 7},
    {{1.4f, 0, 2.2f}, {1.8f, 0.9f, 2.6f}, 5}, {{3.4f, 0, 2.2f}, {3.8f, 0.9f, 2.6f}, 5}, {{5.2f, 0, 0.2f}, {5.8f, 1.8f, 1.4f}, 39},
};

struct Room {
  TemporalModel model;
  Arrangement arrangement;
  PointCloud scan;
};

const Room& room(std::size_t n) {
  static std::size_t cached = 0;
  static Room r;
  if (cached == n) return r;
  r = Room{};
  TriangleMesh all;
  double area = 0;
  for (std::size_t k = 0; k < std::size(kParts); ++k) {
    const TriangleMesh m = boxMesh(kParts[k].mn, kParts[k].mx);
    area += m.area();
    ObjectModel o;
    o.uid = static_cast<std::int32_t>(k);
    o.class_id = kParts[k].cls;
    o.geometry = points::sampleMesh(m, {.density = 10000.0, .seed = 10 + k});
    Pose pose;
    if (kParts[k].cls == 5 || kParts[k].cls == 7 || kParts[k].cls == 39) {
      const Vec3f c = 0.5f * (kParts[k].mn + kParts[k].mx);
      pose = Pose::floor(c.x(), c.z(), 0.0);
      o.geometry = transformed(o.geometry, pose.inverse());
      r.arrangement.placements.push_back({o.uid, pose, 1.0});
    }
    r.model.objects.push_back(o);
    if (r.model.arrangements.empty()) r.model.arrangements.push_back(Arrangement{0, "s0", {}});
    r.model.arrangements[0].placements.push_back({o.uid, pose, 1.0});
    const auto base = static_cast<std::uint32_t>(all.vertices.size());
    for (const auto& v : m.vertices.positions) all.vertices.positions.push_back(v);
    for (const auto& f : m.faces) all.faces.push_back({base + f[0], base + f[1], base + f[2]});
  }
  r.arrangement.step = 1;
  r.scan = points::sampleMesh(all, {.density = static_cast<double>(n) / area, .seed = 2});
  cached = n;
  return r;
}

void BM_TransferLabels(benchmark::State& state) {
  const Room& r = room(static_cast<std::size_t>(state.range(0)));
  std::size_t labelled = 0;
  for (auto _ : state) {
    const auto res = transfer::transferLabels(r.scan, r.model, r.arrangement);
    labelled = res.labelled;
    benchmark::DoNotOptimize(res.instance_id.data());
  }
  state.counters["points_per_s"] = benchmark::Counter(double(r.scan.size()) * double(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["labelled_frac"] = double(labelled) / double(r.scan.size());
}
BENCHMARK(BM_TransferLabels)->Arg(100'000)->Arg(500'000)->Unit(benchmark::kMillisecond)->Iterations(2)->UseRealTime();

void BM_SmoothLabels(benchmark::State& state) {
  const Room& r = room(static_cast<std::size_t>(state.range(0)));
  const auto tr = transfer::transferLabels(r.scan, r.model, r.arrangement);
  std::vector<std::int32_t> noisy = tr.instance_id;
  Rng rng(7);
  for (auto& l : noisy)
    if (rng.uniform() < 0.05) l = static_cast<std::int32_t>(rng.index(std::size(kParts)));
  std::size_t changed = 0;
  for (auto _ : state) {
    const auto res = transfer::smoothLabels(r.scan, noisy, tr.confidence);
    changed = res.changed;
    benchmark::DoNotOptimize(res.labels.data());
  }
  state.counters["points_per_s"] = benchmark::Counter(double(r.scan.size()) * double(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["changed_frac"] = double(changed) / double(r.scan.size());
}
BENCHMARK(BM_SmoothLabels)->Arg(100'000)->Arg(500'000)->Unit(benchmark::kMillisecond)->Iterations(2)->UseRealTime();

// One object (the 1.2 x 0.75 x 0.8 m table, about 3.5 m^2 at 1 cm): its model and a new segment at a
// slightly wrong pose, fused.
void BM_FuseObject(benchmark::State& state) {
  const Room& r = room(500'000);
  const ObjectModel& table = r.model.objects[5];
  const Pose pose = r.arrangement.find(5)->pose;
  PointCloud seg = transformed(table.geometry, Pose::floor(0.01, -0.01, 0.02) * pose);
  seg = points::poissonDisk(seg, {0.012f, 3});
  std::size_t after = 0;
  for (auto _ : state) {
    const auto res = transfer::fuseObject(table.geometry, seg, pose);
    after = res.points_after;
    benchmark::DoNotOptimize(res.geometry.positions.data());
  }
  state.counters["model_points"] = double(table.geometry.size());
  state.counters["segment_points"] = double(seg.size());
  state.counters["points_after"] = double(after);
}
BENCHMARK(BM_FuseObject)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();

}  // namespace
