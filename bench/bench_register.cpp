// Registration of a later scan to the model's frame (engine/register/registration.h) on the cluttered
// preset (seed 1, scene 0, 2.5 cm scans, as `rescan synth --preset cluttered --seed 1` writes it): the
// model from step 0 (store::initModel), the step-1 scan as written (already in the model's frame), and the
// same scan turned and shifted as an own capture comes. CPU kernels (the batch's --device cpu).
//   BM_Register/<case: 0 aligned, 1 yaw -39.8 deg and 0.98 m (the README's own-scans walkthrough),
//   2 yaw 90 deg and (1.5, -0.5) m, 3 yaw 180 deg and (-2, 1) m>: registerScan.
// Counters: the seconds of each phase (registration::RegistrationTimes: s_model = the model's structure,
// s_scan = the scan's, s_field = the static field, s_score = the coarse candidates, s_refine = ICP and the
// fine scores, s_tie = the whole model's tie-break), candidates, applied, the static score and the
// residual of found * motion (metres, degrees).
// Environment: RESCAN_BENCH_VOXEL=<metres> sets RegisterParams::field.voxel (the default 0.04; 0.02 was the
// earlier default), RESCAN_BENCH_DEBUG=1 turns on the debug log (one line per registration, its phases).
//   build/bench/bench_register [--benchmark_filter=BM_Register/0]
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <numbers>

#include "engine/core/log.h"
#include "engine/io/ply.h"
#include "engine/register/registration.h"
#include "engine/store/dataset.h"
#include "engine/store/init_model.h"
#include "engine/synth/dataset_writer.h"

namespace {

using namespace rescan;
constexpr double kDeg = std::numbers::pi / 180.0;

struct Problem {
  TemporalModel model;
  PointCloud scan;  // step 1, in the model's frame
};

const Problem& problem() {
  if (std::getenv("RESCAN_BENCH_DEBUG")) log::setLevel(log::Level::kDebug);
  static const Problem p = [] {
    Problem x;
    const std::filesystem::path root = std::filesystem::temp_directory_path() / "rescan_bench_register";
    synth::writeDataset({.out = root, .preset = synth::Preset::kCluttered, .seed = 1, .scenes = 1, .steps = 2});
    const store::Dataset ds = store::openDataset(root);
    const store::Scene& scene = ds.scenes.at(0);
    const PointCloud first = io::readPointCloud(scene.steps.at(0).ply.string(), {.require_labels = true});
    x.scan = io::readPointCloud(scene.steps.at(1).ply.string());
    x.model = store::initModel(first, "step0").model;
    return x;
  }();
  return p;
}

Pose motion(int which) {
  switch (which) {
    case 1: return Pose::floor(0.75, -0.63, -39.8 * kDeg, 0.0);
    case 2: return Pose::floor(1.5, -0.5, 90.0 * kDeg, 0.0);
    case 3: return Pose::floor(-2.0, 1.0, 180.0 * kDeg, 0.0);
    default: return Pose::identity();
  }
}

void BM_Register(benchmark::State& state) {
  const Problem& p = problem();
  const Pose m = motion(static_cast<int>(state.range(0)));
  const PointCloud scan = state.range(0) == 0 ? p.scan : transformed(p.scan, m);
  registration::Registration r;
  registration::RegistrationTimes sum;
  for (auto _ : state) {
    registration::RegisterParams rp;
    if (const char* v = std::getenv("RESCAN_BENCH_VOXEL")) rp.field.voxel = std::strtof(v, nullptr);
    r = registration::registerScan(p.model, scan, nullptr, "bench", rp);
    sum.model_structure += r.times.model_structure;
    sum.scan_structure += r.times.scan_structure;
    sum.static_field += r.times.static_field;
    sum.score += r.times.score;
    sum.refine += r.times.refine;
    sum.tie_break += r.times.tie_break;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["s_model"] = sum.model_structure / n;
  state.counters["s_scan"] = sum.scan_structure / n;
  state.counters["s_field"] = sum.static_field / n;
  state.counters["s_score"] = sum.score / n;
  state.counters["s_refine"] = sum.refine / n;
  state.counters["s_tie"] = sum.tie_break / n;
  state.counters["candidates"] = static_cast<double>(r.candidates);
  state.counters["applied"] = r.applied ? 1.0 : 0.0;
  state.counters["static_score"] = r.static_score;
  const Pose residual = r.found * m;
  state.counters["resid_m"] = residual.t.norm();
  state.counters["resid_deg"] = Pose::identity().rotationAngleTo(residual) / kDeg;
  state.counters["scan_points"] = static_cast<double>(scan.size());
}
BENCHMARK(BM_Register)->DenseRange(0, 3)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace

