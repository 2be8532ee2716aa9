#pragma once
// VK_CHECK(expr): throws rescan::GpuError("<expr>: VK_ERROR_... (file:line)") when expr is not VK_SUCCESS.
#include <vulkan/vulkan.h>

#include <string>

#include "engine/core/error.h"

namespace rescan::gpu {

const char* resultName(VkResult result);
[[noreturn]] void throwVk(const char* expr, VkResult result, const char* file, int line);

}  // namespace rescan::gpu

#define VK_CHECK(expr)                                                                     \
  do {                                                                                     \
    const VkResult rescan_vk_result_ = (expr);                                             \
    if (rescan_vk_result_ != VK_SUCCESS)                                                   \
      ::rescan::gpu::throwVk(#expr, rescan_vk_result_, __FILE__, __LINE__);                \
  } while (0)
