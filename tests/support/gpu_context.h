#pragma once
// Vulkan in the tests. One context per test binary (lavapipe on a machine without a GPU), opened on
// first use and shared by its tests: sharedContext() is nullptr when no device works, and tests then run
// the CPU reference only or skip what needs Vulkan through RESCAN_SKIP_UNLESS_VULKAN. Where a run must
// exercise the GPU (vulkanRequired(): CI=true, as CI services set it, or RESCAN_REQUIRE_VULKAN=1), that
// macro fails the test instead of skipping it, so a CI machine that lost its Vulkan driver fails the
// suite rather than passing without the GPU tests. Header-only so that only the tests that use the GPU
// link Vulkan.
#include <gtest/gtest.h>

#include <cstdlib>
#include <exception>
#include <memory>
#include <string>
#include <string_view>

#include "engine/gpu/context.h"

namespace rescan::fixtures {

// True when a missing Vulkan device must fail the tests that need one: CI=true or RESCAN_REQUIRE_VULKAN=1.
inline bool vulkanRequired() {
  const char* ci = std::getenv("CI");
  const char* req = std::getenv("RESCAN_REQUIRE_VULKAN");
  return (ci != nullptr && std::string_view(ci) == "true") || (req != nullptr && std::string_view(req) == "1");
}

struct SharedVulkan {
  std::unique_ptr<gpu::Context> ctx;  // nullptr when no device works
  std::string error;                  // why, when ctx is nullptr
};

// The binary's shared context, created on first use with the default ContextParams (RESCAN_VK_DEVICE
// picks the device, as in gpu::openContext).
inline const SharedVulkan& sharedVulkan() {
  static const SharedVulkan v = [] {
    SharedVulkan s;
    try {
      s.ctx = std::make_unique<gpu::Context>();
    } catch (const std::exception& e) {
      s.error = e.what();
    }
    return s;
  }();
  return v;
}

inline gpu::Context* sharedContext() { return sharedVulkan().ctx.get(); }

// The note RESCAN_SKIP_UNLESS_VULKAN appends when it fails a test.
inline std::string vulkanRequiredNote() {
  const std::string& why = sharedVulkan().error;
  return " (a Vulkan device is required: CI=true or RESCAN_REQUIRE_VULKAN=1" +
         (why.empty() ? std::string() : "; creating the shared context said: " + why) + ")";
}

}  // namespace rescan::fixtures

// In a test body or SetUp(): when `available` is false, skips the test with the message `why`, or fails it
// where fixtures::vulkanRequired(). Every test that needs Vulkan starts with it.
#define RESCAN_SKIP_UNLESS_VULKAN(available, why)                          \
  switch (0)                                                               \
  case 0:                                                                  \
  default:                                                                 \
    if (available) {                                                       \
    } else if (::rescan::fixtures::vulkanRequired())                       \
      GTEST_FAIL() << (why) << ::rescan::fixtures::vulkanRequiredNote();   \
    else                                                                   \
      GTEST_SKIP() << (why)
