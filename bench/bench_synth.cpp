// Synthetic benchmark generation and the Embree RayCaster.
//   BM_RayCasterCamera/<frames>: rays per second of 640x480 camera frames in a furnished room.
//   BM_GenerateScene: layout and motion only (no scanning).
//   BM_ScanStep: one simulated handheld scan of a paper-preset room (ray casting, fusion, Poisson, normals).
//   BM_PresetTiny / BM_PresetPaper: a whole preset written to a temporary folder (paper: a few iterations).
#include <benchmark/benchmark.h>

#include <filesystem>

#include "engine/spatial/ray_caster.h"
#include "engine/synth/dataset_writer.h"

namespace {

using namespace rescan;

const synth::SyntheticScene& paperScene() {
  static const synth::SyntheticScene s = synth::generateScene(synth::presetSceneParams(synth::Preset::kPaper, 2), 7, "bench");
  return s;
}

void BM_RayCasterCamera(benchmark::State& state) {
  const auto& scene = paperScene();
  const spatial::RayCaster caster(scene.meshes[0]);
  const auto path = synth::cameraPath(scene.room, synth::stepBoxes(scene, 0), {}, 3);
  synth::CameraParams cam;
  const float fx = 0.5f * cam.width / std::tan(0.5f * cam.hfov_deg * 3.14159265f / 180.f);
  const float fy = 0.5f * cam.height / std::tan(0.5f * cam.vfov_deg * 3.14159265f / 180.f);
  std::vector<spatial::Ray> rays;
  const int frames = static_cast<int>(state.range(0));
  for (int f = 0; f < frames; ++f) {
    const Pose& p = path[static_cast<std::size_t>(f) % path.size()];
    for (int v = 0; v < cam.height; ++v)
      for (int u = 0; u < cam.width; ++u)
        rays.push_back({p.t.cast<float>(), p.R.cast<float>() * Vec3f((u + 0.5f - 0.5f * cam.width) / fx, (v + 0.5f - 0.5f * cam.height) / fy, 1.f), 0.f, 4.f});
  }
  std::vector<spatial::RayHit> hits(rays.size());
  for (auto _ : state) {
    caster.cast(rays, hits);
    benchmark::DoNotOptimize(hits.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(rays.size()));
  state.counters["triangles"] = static_cast<double>(caster.faceCount());
}
BENCHMARK(BM_RayCasterCamera)->Arg(1)->Arg(8)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_RayCasterSerial(benchmark::State& state) {
  const auto& scene = paperScene();
  const spatial::RayCaster caster(scene.meshes[0]);
  const auto path = synth::cameraPath(scene.room, synth::stepBoxes(scene, 0), {}, 3);
  synth::CameraParams cam;
  std::vector<spatial::Ray> rays;
  const Pose& p = path[0];
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u)
      rays.push_back({p.t.cast<float>(), p.R.cast<float>() * Vec3f((u - 320.f) / 577.f, (v - 240.f) / 579.f, 1.f), 0.f, 4.f});
  std::vector<spatial::RayHit> hits(rays.size());
  for (auto _ : state) {
    caster.cast(rays, hits, false);
    benchmark::DoNotOptimize(hits.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(rays.size()));
}
BENCHMARK(BM_RayCasterSerial)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ScanFrame(benchmark::State& state) {
  const auto& scene = paperScene();
  const spatial::RayCaster caster(scene.meshes[0]);
  const auto path = synth::cameraPath(scene.room, synth::stepBoxes(scene, 0), {}, 3);
  std::size_t n = 0;
  for (auto _ : state) {
    const auto f = synth::scanFrame(caster, scene.meshes[0], path[n % path.size()], {}, {}, n, true);
    benchmark::DoNotOptimize(f.points.positions.data());
    ++n;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * 640 * 480);
}
BENCHMARK(BM_ScanFrame)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_GenerateScene(benchmark::State& state) {
  std::uint64_t seed = 0;
  for (auto _ : state) {
    const auto s = synth::generateScene(synth::presetSceneParams(synth::Preset::kPaper, static_cast<int>(seed % 13)), seed, "bench");
    benchmark::DoNotOptimize(s.steps.data());
    ++seed;
  }
}
BENCHMARK(BM_GenerateScene)->Unit(benchmark::kMillisecond);

void BM_ScanStep(benchmark::State& state) {
  const auto& scene = paperScene();
  const auto params = synth::presetScanParams(synth::Preset::kPaper);
  for (auto _ : state) {
    const auto r = synth::scanScene(scene, 0, params, 11);
    state.counters["points"] = static_cast<double>(r.cloud.size());
    state.counters["frames"] = static_cast<double>(r.path.size());
  }
}
BENCHMARK(BM_ScanStep)->Unit(benchmark::kMillisecond)->Iterations(2)->UseRealTime();

void writePreset(benchmark::State& state, synth::Preset preset) {
  const auto dir = std::filesystem::temp_directory_path() / ("rescan_bench_synth_" + std::string(synth::presetName(preset)));
  for (auto _ : state) {
    std::filesystem::remove_all(dir);
    synth::DatasetParams p;
    p.out = dir;
    p.preset = preset;
    const auto s = synth::writeDataset(p);
    state.counters["scans"] = static_cast<double>(s.scans);
    state.counters["points_per_scan"] = static_cast<double>(s.points) / static_cast<double>(std::max<std::size_t>(1, s.scans));
  }
  std::filesystem::remove_all(dir);
}
void BM_PresetTiny(benchmark::State& state) { writePreset(state, synth::Preset::kTiny); }
void BM_PresetPaper(benchmark::State& state) { writePreset(state, synth::Preset::kPaper); }
BENCHMARK(BM_PresetTiny)->Unit(benchmark::kMillisecond)->Iterations(3)->UseRealTime();
BENCHMARK(BM_PresetPaper)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

}  // namespace
