#pragma once
// The kernels' device of one benchmark run, from its device argument: nullptr (the CPU reference) when
// `vulkan` is false, else the first Vulkan device (lavapipe here, a GPU where there is one). Without a
// Vulkan device the run is skipped (SkipWithError) and false returned.
#include <benchmark/benchmark.h>

#include <memory>

#include "engine/gpu/context.h"

namespace rescan::bench {

inline bool openDevice(benchmark::State& state, bool vulkan, std::unique_ptr<gpu::Context>& ctx) {
  ctx.reset();
  if (!vulkan) return true;
  ctx = gpu::openContext(gpu::DeviceKind::kAuto);
  if (!ctx) state.SkipWithError("no Vulkan device");
  return ctx != nullptr;
}

}  // namespace rescan::bench
