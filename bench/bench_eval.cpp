// Evaluation cost: countStep (one pass over a scan's labels) and computeReport (the metrics from the
// counts), on synthetic label arrays sized by the benchmark argument (points per scan).
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "engine/eval/metrics.h"

namespace {

using namespace rescan;

struct Labels {
  std::vector<std::int32_t> gc, gi, pc, pi;
};

// ~40 instances in runs of points (as in a real scan, objects are contiguous), 5% label noise.
Labels makeLabels(std::size_t n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  Labels l;
  l.gc.reserve(n), l.gi.reserve(n), l.pc.reserve(n), l.pi.reserve(n);
  const std::size_t per = n / 40 + 1;
  for (std::size_t i = 0; i < n; ++i) {
    const auto inst = static_cast<std::int32_t>(i / per);
    const std::int32_t cls = 1 + inst % 40;
    l.gc.push_back(cls);
    l.gi.push_back(inst);
    const bool noisy = rng() % 100 < 5;
    l.pc.push_back(noisy ? static_cast<std::int32_t>(rng() % 41) : cls);
    l.pi.push_back(noisy ? static_cast<std::int32_t>(rng() % 45) - 1 : inst);
  }
  return l;
}

void BM_CountStep(benchmark::State& state) {
  const Labels l = makeLabels(static_cast<std::size_t>(state.range(0)), 1);
  for (auto _ : state) {
    auto c = eval::countStep({l.gc, l.gi, l.pc, l.pi, nullptr, std::nullopt});
    benchmark::DoNotOptimize(c);
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_CountStep)->Arg(100'000)->Arg(1'000'000)->Unit(benchmark::kMillisecond);

void BM_ComputeReport(benchmark::State& state) {
  std::vector<eval::StepCounts> steps;
  for (int k = 0; k < state.range(0); ++k) {
    const Labels l = makeLabels(200'000, static_cast<std::uint32_t>(k));
    std::string scene = "scene";      // 13 scenes, as the paper's dataset
    scene += std::to_string(k % 13);  // (appending avoids GCC 12's false -Wrestrict on "s" + string)
    steps.push_back(eval::countStep({l.gc, l.gi, l.pc, l.pi, nullptr, std::nullopt}, scene, k));
  }
  for (auto _ : state) {
    auto r = eval::computeReport(steps);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_ComputeReport)->Arg(45)->Unit(benchmark::kMillisecond);

}  // namespace
