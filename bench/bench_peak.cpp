// The Vulkan device's peak arithmetic rate (bench/peak.h): pure fused multiply-add work over a range of
// invocation counts, so the point where the device is full shows. The kernel benchmarks (bench_score,
// bench_propose) report their useful arithmetic as a fraction of the best of these (`frac_device_peak`).
#include <benchmark/benchmark.h>

#include <memory>

#include "bench/peak.h"
#include "engine/gpu/context.h"

namespace rescan {
namespace {

void BM_PeakFmaVulkan(benchmark::State& state) {
  static const std::unique_ptr<gpu::Context> ctx = gpu::openContext(gpu::DeviceKind::kAuto);
  if (!ctx) {
    state.SkipWithError("no Vulkan device");
    return;
  }
  const auto invocations = static_cast<std::uint32_t>(state.range(0));
  const auto iterations = static_cast<std::uint32_t>(state.range(1));
  double flops = 0.0, best = 0.0;
  for (auto _ : state) {
    const bench::PeakRun run = bench::measurePeak(*ctx, invocations, iterations, 1);
    state.SetIterationTime(run.seconds);
    flops = run.flops;
    best = std::max(best, run.rate());
  }
  state.counters["GFLOP_per_s"] = benchmark::Counter(flops * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["best_GFLOP_per_s"] = best * 1e-9;
  state.SetLabel(ctx->deviceName());
}
BENCHMARK(BM_PeakFmaVulkan)
    ->ArgsProduct({{1 << 10, 1 << 13, 1 << 16, 1 << 19}, {2048}})
    ->Unit(benchmark::kMillisecond)
    ->UseManualTime();

}  // namespace
}  // namespace rescan
