// The cost curve: one inductive step (engine/pipeline/step.h) on synthetic cluttered rooms of growing
// size, seconds per stage and peak memory, against the scan's points and against the room's objects.
//   BM_CostPoints/<spacing in 0.1 mm>: cluttered scene 2 (an office, about 50 objects) scanned at 3.4, 1.7,
//     0.85 and 0.43 cm: about 50 k, 200 k, 800 k and 3 M points a scan.
//   BM_CostObjects/<objects>: the same room kind at the preset's 2.5 cm drawn with 10, 30, 60 or 120
//     annotated objects (doors, windows, pictures, cabinets and shelves among them, which the model keeps
//     static: the `objects` counter is the dynamic ones the step proposes). The room grows beyond 60, so
//     the points do too (a counter as well).
// Second argument: 0 CPU reference kernels, 1 Vulkan (lavapipe here; skipped without a device).
// Counters: seconds of each stage and of the step, scan points, dynamic objects, each stage's and the
// step's peak resident memory above what was resident before the step (freed heap returned first; the model, the scans and the
// synthesis are resident already: bytes_per_point is that peak over the scan's points). Each room is synthesised once (two steps, a mover,
// seed 1) and kept in memory for both devices.
// After the benchmarks the same numbers are written as a PNG of log10 seconds against log10 size, one
// panel per sweep and device, one line per stage: --plot FILE (default cost_curve.png).
#include <benchmark/benchmark.h>
#include <malloc.h>

#include <cmath>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "bench/device.h"
#include "engine/gpu/context.h"
#include "engine/pipeline/step.h"
#include "engine/store/init_model.h"
#include "engine/synth/dataset_writer.h"
#include "engine/synth/scene.h"
#include "render/plot.h"
#include "render/png.h"

namespace rescan {
namespace {

struct Room {
  PointCloud scan0, scan1;
  TemporalModel model;
  std::size_t objects = 0;  // dynamic objects of the model
};

synth::SceneParams roomParams(int objects) {
  synth::SceneParams sp = synth::presetSceneParams(synth::Preset::kCluttered, 2);
  sp.steps = 2;
  if (objects > 0) {
    sp.room.objects = {objects, objects};
    if (objects < 40) {  // fewer pieces of furniture, so that props can still be counted down to the total
      sp.room.cabinets = sp.room.fittings = sp.room.shelves = {0, 1};
      sp.room.desks = {1, 1};
      sp.room.bookshelves = sp.room.counters = sp.room.televisions = sp.room.whiteboards = {0, 0};
      sp.room.boxes = sp.room.others = {0, 1};
    }
    if (objects > 60) {  // a bigger room, with room for more on every support and on the floor
      const float grow = static_cast<float>(objects) / 60.0f;
      sp.room.min_surface *= grow;
      sp.room.max_surface *= grow;
      sp.room.max_width = sp.room.max_depth = 10.0f;
      sp.room.desks = {3, 4};
      sp.room.dining_sets = {1, 2};
      sp.room.cabinets = {3, 5};
      sp.room.shelves = {3, 4};
      sp.room.boxes = sp.room.others = {3, 5};
      sp.room.props_per_support = {1, 12};
      sp.room.floor_props = {3, 40};
      sp.room.small_prop_share = 1.0f;
      sp.room.class_budget = 0;
    }
  }
  return sp;
}

// Synthesised once per (spacing, objects); `spacing` 0: the preset's.
const Room& room(float spacing, int objects) {
  static std::map<std::pair<float, int>, std::unique_ptr<Room>> cache;
  auto& slot = cache[{spacing, objects}];
  if (slot) return *slot;
  const synth::SyntheticScene scene = synth::generateScene(roomParams(objects), 1, "cost_curve");
  const synth::ScanParams sp = spacing > 0.f ? synth::scanParamsWithSpacing(synth::Preset::kCluttered, spacing)
                                             : synth::presetScanParams(synth::Preset::kCluttered);
  auto r = std::make_unique<Room>();
  r->scan0 = synth::scanScene(scene, 0, sp, 1).cloud;
  r->scan1 = synth::scanScene(scene, 1, sp, 1).cloud;
  r->model = store::initModel(r->scan0, "cost_curve_0").model;
  for (const ObjectModel& o : r->model.objects) r->objects += r->model.isStatic(o) ? 0 : 1;
  slot = std::move(r);
  return *slot;
}

// Resident memory (kB) from /proc/self/status: VmRSS now, VmHWM the peak since the last reset.
long statusKb(const std::string& key) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(key + ":", 0) == 0) return std::stol(line.substr(key.size() + 1));
  return -1;
}
// Freed heap given back first (glibc keeps it resident otherwise), then VmHWM := VmRSS (Linux >= 4.0).
void resetPeak() {
  malloc_trim(0);
  std::ofstream("/proc/self/clear_refs") << "5";
}

struct Row {
  std::string sweep;  // "points" or "objects"
  bool vulkan = false;
  double size = 0.0;  // scan points or dynamic objects
  std::map<std::string, double> seconds;  // per stage, and "step"
};
std::vector<Row>& rows() {
  static std::vector<Row> r;
  return r;
}

void runStep(benchmark::State& state, const Room& r, const char* sweep, double size) {
  std::unique_ptr<gpu::Context> ctx;
  if (!bench::openDevice(state, state.range(1) == 1, ctx)) return;
  pipeline::StepInput in;
  in.model = &r.model;
  in.scan = &r.scan1;
  in.previous_scan = &r.scan0;
  in.scan_name = "cost_curve_1";
  Row row{sweep, ctx != nullptr, size, {}};
  long before = 0, peak = 0;
  // Each stage's own peak above the step's start: VmHWM read and reset as the next stage starts.
  std::map<std::string, long> stage_peak;
  std::string current;
  const auto closeStage = [&] {
    if (!current.empty()) stage_peak[current] = std::max(stage_peak[current], statusKb("VmHWM") - before);
    std::ofstream("/proc/self/clear_refs") << "5";
  };
  in.on_stage = [&](std::string_view stage) {
    closeStage();
    current = std::string(stage);
  };
  for (auto _ : state) {
    resetPeak();
    before = statusKb("VmRSS");
    current.clear();
    const pipeline::StepResult res = pipeline::runStep(in, ctx.get(), pipeline::StepParams{});
    closeStage();
    peak = before;
    for (const auto& [stage, kb] : stage_peak) peak = std::max(peak, before + kb);
    for (const auto& [stage, kb] : stage_peak) state.counters["peak_" + stage + "_MiB"] = static_cast<double>(kb) / 1024.0;
    for (const pipeline::StageTime& t : res.times) {
      state.counters[t.stage + "_s"] = t.seconds;
      row.seconds[t.stage] = t.seconds;
    }
    state.counters["step_s"] = res.seconds;
    row.seconds["step"] = res.seconds;
  }
  state.counters["points"] = static_cast<double>(r.scan1.size());
  state.counters["objects"] = static_cast<double>(r.objects);
  state.counters["peak_MiB"] = static_cast<double>(peak - before) / 1024.0;
  state.counters["bytes_per_point"] = static_cast<double>(peak - before) * 1024.0 / static_cast<double>(r.scan1.size());
  state.SetLabel(kernels::deviceName(ctx.get()));
  rows().push_back(row);
}

void BM_CostPoints(benchmark::State& state) {
  const Room& r = room(static_cast<float>(state.range(0)) * 1e-4f, 0);
  runStep(state, r, "points", static_cast<double>(r.scan1.size()));
}
BENCHMARK(BM_CostPoints)->ArgsProduct({{340, 170, 85, 43}, {0, 1}})->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

void BM_CostObjects(benchmark::State& state) {
  const Room& r = room(0.f, static_cast<int>(state.range(0)));
  runStep(state, r, "objects", static_cast<double>(r.objects));
}
BENCHMARK(BM_CostObjects)->ArgsProduct({{10, 30, 60, 120}, {0, 1}})->Iterations(1)->Unit(benchmark::kSecond)->UseRealTime();

// log10 seconds against log10 size: one panel per (sweep, device), one series per stage.
void writePlot(const std::string& path) {
  const char* stages[] = {"register", "propose", "static", "arrange", "transfer", "smooth", "update", "step"};
  const Rgb colours[] = {{120, 120, 120}, {200, 50, 40}, {60, 150, 60}, {60, 90, 170},
                                 {200, 150, 30}, {140, 60, 160}, {40, 160, 170}, {0, 0, 0}};
  std::vector<render::PlotPanel> panels;
  for (const char* sweep : {"points", "objects"})
    for (const bool vulkan : {false, true}) {
      render::PlotPanel panel;
      panel.title = std::string("log10 s vs log10 ") + sweep + (vulkan ? ", vulkan" : ", cpu");
      panel.y_min = -2.0;
      panel.y_max = 2.0;
      std::vector<const Row*> in;
      for (const Row& r : rows())
        if (r.sweep == sweep && r.vulkan == vulkan) in.push_back(&r);
      if (in.empty()) continue;
      for (const Row* r : in) panel.x.push_back(std::log10(r->size));
      for (std::size_t s = 0; s < std::size(stages); ++s) {
        render::PlotSeries series{stages[s], colours[s], {}};
        for (const Row* r : in) {
          const auto it = r->seconds.find(stages[s]);
          series.values.push_back(it == r->seconds.end() ? std::nan("") : std::log10(std::max(it->second, 1e-2)));
        }
        panel.series.push_back(std::move(series));
      }
      panels.push_back(std::move(panel));
    }
  if (panels.empty()) return;
  render::PlotParams pp;
  pp.title = "Rescan engine: one inductive step on cluttered rooms (bench_cost_curve)";
  pp.columns = 2;
  pp.panel_width = 640;
  pp.panel_height = 280;
  render::writePng(render::plotPanels(panels, pp), path);
  std::cout << "plot: " << path << "\n";
}

}  // namespace
}  // namespace rescan

int main(int argc, char** argv) {
  std::string plot = "cost_curve.png";
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--plot" && i + 1 < argc) plot = argv[++i];
    else if (a.rfind("--plot=", 0) == 0) plot = a.substr(7);
    else args.push_back(argv[i]);
  }
  int n = static_cast<int>(args.size());
  benchmark::Initialize(&n, args.data());
  if (benchmark::ReportUnrecognizedArguments(n, args.data())) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  rescan::writePlot(plot);
  return 0;
}
