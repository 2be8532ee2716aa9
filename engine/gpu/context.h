#pragma once
// The one RAII Vulkan context of the process: instance, physical device, logical device, one queue family with
// compute (and graphics where the device has it, for render/), a command pool and a pipeline cache.
// Not copyable or movable; Buffer and ComputePipeline borrow it and must be destroyed first.
// Every Vulkan failure throws GpuError naming the call and the VkResult (VK_CHECK in vk_check.h).
// Device features enabled where the device has them: largePoints (point splats in render/), shaderInt64.
#include <vulkan/vulkan.h>

#include <functional>
#include <memory>
#include <string>
#include <string_view>

namespace rescan::gpu {

struct ContextParams {
  // Case-insensitive substring of the device name to pick (e.g. "llvmpipe", "H100"). Empty: the
  // RESCAN_VK_DEVICE environment variable if set, else the first discrete, then integrated, then any GPU,
  // then a CPU device (lavapipe). A given name that matches no device is an error.
  std::string device;
  bool validation = false;  // enable VK_LAYER_KHRONOS_validation when installed (debugging only)
};

class Context {
 public:
  explicit Context(const ContextParams& params = {});  // throws GpuError
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  VkInstance instance() const { return instance_; }
  VkPhysicalDevice physicalDevice() const { return physical_; }
  VkDevice device() const { return device_; }
  VkQueue queue() const { return queue_; }
  std::uint32_t queueFamily() const { return queue_family_; }
  VkCommandPool commandPool() const { return pool_; }
  VkPipelineCache pipelineCache() const { return cache_; }
  const VkPhysicalDeviceProperties& properties() const { return props_; }
  const VkPhysicalDeviceMemoryProperties& memoryProperties() const { return mem_props_; }

  const std::string& deviceName() const { return name_; }
  bool isCpuDevice() const { return props_.deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU; }  // lavapipe
  bool supportsGraphics() const { return graphics_; }  // the queue family also does graphics

  // A memory type index with all of `want` among `type_bits`; throws GpuError when there is none.
  std::uint32_t findMemoryType(std::uint32_t type_bits, VkMemoryPropertyFlags want) const;

  // Records commands with `record` into a fresh primary command buffer, submits it and waits for the
  // fence. Thread-safe (one submission at a time). Throws GpuError; a throwing `record` submits nothing.
  void submit(const std::function<void(VkCommandBuffer)>& record);

 private:
  VkInstance instance_ = VK_NULL_HANDLE;
  VkPhysicalDevice physical_ = VK_NULL_HANDLE;
  VkDevice device_ = VK_NULL_HANDLE;
  VkQueue queue_ = VK_NULL_HANDLE;
  std::uint32_t queue_family_ = 0;
  VkCommandPool pool_ = VK_NULL_HANDLE;
  VkPipelineCache cache_ = VK_NULL_HANDLE;
  VkPhysicalDeviceProperties props_{};
  VkPhysicalDeviceMemoryProperties mem_props_{};
  std::string name_;
  bool graphics_ = false;
  struct Lock;
  std::unique_ptr<Lock> lock_;
  void destroy() noexcept;
};

// Which implementation of the kernels to use (CLI --device cpu|vulkan|auto).
enum class DeviceKind { kAuto, kCpu, kVulkan };
// "auto", "cpu" or "vulkan"; throws InvalidArgument for anything else.
DeviceKind parseDeviceKind(std::string_view text);
std::string_view deviceKindName(DeviceKind kind);

// kCpu: nullptr (CPU reference paths). kVulkan: a context or GpuError. kAuto: a context, or nullptr
// after one warning through the logger when no Vulkan device exists or creation fails (never a crash).
std::unique_ptr<Context> openContext(DeviceKind kind, const ContextParams& params = {});

}  // namespace rescan::gpu
