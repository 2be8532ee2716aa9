#pragma once
// A Vulkan device's peak arithmetic rate, measured: shaders/peak_fma.comp runs PEAK_CHAINS independent vec4
// fused multiply-add chains per invocation over enough invocations to fill the device, and the best of a
// few dispatches counts. The kernel benchmarks report their useful arithmetic as a fraction of it
// (`frac_device_peak`), so the fraction is against the device they ran on, lavapipe or a GPU.
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <map>
#include <string>

#include "engine/gpu/buffer.h"
#include "engine/gpu/compute_pipeline.h"
#include "engine/gpu/context.h"
#include "shaders/peak_fma.comp.spv.h"
#include "shaders/shared/peak_fma_layout.h"

namespace rescan::bench {

struct PeakRun {
  double flops = 0.0;    // arithmetic done by one dispatch
  double seconds = 0.0;  // the fastest dispatch, wall time including submission and wait
  double rate() const { return seconds > 0.0 ? flops / seconds : 0.0; }
};

// `invocations` x `iterations` x PEAK_FLOPS_PER_ITERATION flops per dispatch, best of `repeats` dispatches
// (the first, which may compile the pipeline, is not counted). Throws GpuError.
inline PeakRun measurePeak(gpu::Context& ctx, std::uint32_t invocations = 1u << 16, std::uint32_t iterations = 2048,
                           int repeats = 3) {
  gpu::ComputePipeline pipeline(ctx, kPeakFmaCompSpv, PEAK_BINDING_COUNT, sizeof(shaders::PeakPush), "peak_fma");
  gpu::Buffer out(ctx, std::uint64_t{invocations} * 4);
  const gpu::Buffer* bufs[] = {&out};
  const shaders::PeakPush push{iterations, invocations, 0.999f, 1e-4f};
  PeakRun run;
  run.flops = double(invocations) * double(iterations) * PEAK_FLOPS_PER_ITERATION;
  for (int r = 0; r <= repeats; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    pipeline.run(bufs, &push, gpu::groupsFor(invocations, PEAK_WORKGROUP));
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (r > 0 && (run.seconds == 0.0 || s < run.seconds)) run.seconds = s;
  }
  return run;
}

// The device's peak in flops per second, measured once per device per process: the invocations double
// from 4096 until one dispatch takes at least 50 ms (so a GPU is full and submission costs little), then
// the best of three dispatches of that size.
inline double devicePeakFlops(gpu::Context& ctx) {
  static std::map<std::string, double> cache;
  auto it = cache.find(ctx.deviceName());
  if (it == cache.end()) {
    std::uint32_t invocations = 1u << 12;
    while (invocations < (1u << 24) && measurePeak(ctx, invocations, 1024, 1).seconds < 0.05) invocations *= 2;
    it = cache.emplace(ctx.deviceName(), measurePeak(ctx, invocations, 1024, 3).rate()).first;
  }
  return it->second;
}

}  // namespace rescan::bench
