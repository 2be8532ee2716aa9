#pragma once
// One Vulkan context per test binary (lavapipe on a machine without a GPU), opened on first use and shared
// by its tests; nullptr when no device works (tests then run the CPU reference only, or skip what needs
// Vulkan). Header-only so that only the tests that use the GPU link it.
#include <memory>

#include "engine/gpu/context.h"

namespace rescan::fixtures {

inline gpu::Context* sharedContext() {
  static std::unique_ptr<gpu::Context> ctx = gpu::openContext(gpu::DeviceKind::kAuto);
  return ctx.get();
}

}  // namespace rescan::fixtures
