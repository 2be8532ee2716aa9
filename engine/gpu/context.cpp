// gpu::Context: instance -> physical device choice -> device + queue -> command pool + pipeline cache,
// torn down in reverse order. Also VK_CHECK's error text and openContext's CPU fallback.
#include "engine/gpu/context.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <vector>

#include "engine/core/error.h"
#include "engine/core/log.h"
#include "engine/gpu/vk_check.h"

namespace rescan::gpu {

const char* resultName(VkResult r) {
  switch (r) {
#define RESCAN_VK_CASE(x) \
  case x:                 \
    return #x;
    RESCAN_VK_CASE(VK_SUCCESS)
    RESCAN_VK_CASE(VK_NOT_READY)
    RESCAN_VK_CASE(VK_TIMEOUT)
    RESCAN_VK_CASE(VK_INCOMPLETE)
    RESCAN_VK_CASE(VK_ERROR_OUT_OF_HOST_MEMORY)
    RESCAN_VK_CASE(VK_ERROR_OUT_OF_DEVICE_MEMORY)
    RESCAN_VK_CASE(VK_ERROR_INITIALIZATION_FAILED)
    RESCAN_VK_CASE(VK_ERROR_DEVICE_LOST)
    RESCAN_VK_CASE(VK_ERROR_MEMORY_MAP_FAILED)
    RESCAN_VK_CASE(VK_ERROR_LAYER_NOT_PRESENT)
    RESCAN_VK_CASE(VK_ERROR_EXTENSION_NOT_PRESENT)
    RESCAN_VK_CASE(VK_ERROR_FEATURE_NOT_PRESENT)
    RESCAN_VK_CASE(VK_ERROR_INCOMPATIBLE_DRIVER)
    RESCAN_VK_CASE(VK_ERROR_TOO_MANY_OBJECTS)
    RESCAN_VK_CASE(VK_ERROR_FORMAT_NOT_SUPPORTED)
    RESCAN_VK_CASE(VK_ERROR_FRAGMENTED_POOL)
    RESCAN_VK_CASE(VK_ERROR_OUT_OF_POOL_MEMORY)
    RESCAN_VK_CASE(VK_ERROR_INVALID_SHADER_NV)
#undef RESCAN_VK_CASE
    default:
      return "VK_ERROR_UNKNOWN";
  }
}

void throwVk(const char* expr, VkResult result, const char* file, int line) {
  const char* base = std::strrchr(file, '/');
  throw GpuError(std::string(expr) + ": " + resultName(result) + " (" + (base ? base + 1 : file) + ":" +
                 std::to_string(line) + ")");
}

namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

int typeRank(VkPhysicalDeviceType t) {
  switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return 0;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return 1;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return 2;
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return 3;
    default: return 4;
  }
}

// A queue family with compute, preferring one that also does graphics (render/ needs it).
bool pickQueueFamily(VkPhysicalDevice dev, std::uint32_t& family, bool& graphics) {
  std::uint32_t n = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(dev, &n, nullptr);
  std::vector<VkQueueFamilyProperties> fams(n);
  vkGetPhysicalDeviceQueueFamilyProperties(dev, &n, fams.data());
  int best = -1;
  for (std::uint32_t i = 0; i < n; ++i) {
    if (!(fams[i].queueFlags & VK_QUEUE_COMPUTE_BIT) || fams[i].queueCount == 0) continue;
    const bool g = (fams[i].queueFlags & VK_QUEUE_GRAPHICS_BIT) != 0;
    if (best < 0 || (g && !graphics)) {
      best = static_cast<int>(i);
      graphics = g;
    }
  }
  if (best < 0) return false;
  family = static_cast<std::uint32_t>(best);
  return true;
}

}  // namespace

struct Context::Lock {
  std::mutex mutex;
};

Context::Context(const ContextParams& params) : lock_(std::make_unique<Lock>()) {
  try {
    const VkApplicationInfo app{.sType = VK_STRUCTURE_TYPE_APPLICATION_INFO,
                                .pApplicationName = "rescan",
                                .applicationVersion = VK_MAKE_VERSION(0, 1, 0),
                                .pEngineName = "rescan",
                                .engineVersion = VK_MAKE_VERSION(0, 1, 0),
                                .apiVersion = VK_API_VERSION_1_1};
    std::vector<const char*> layers;
    if (params.validation) {
      std::uint32_t n = 0;
      vkEnumerateInstanceLayerProperties(&n, nullptr);
      std::vector<VkLayerProperties> props(n);
      vkEnumerateInstanceLayerProperties(&n, props.data());
      for (const auto& p : props)
        if (std::strcmp(p.layerName, "VK_LAYER_KHRONOS_validation") == 0) layers.push_back("VK_LAYER_KHRONOS_validation");
      if (layers.empty()) log::warn("gpu: validation requested but VK_LAYER_KHRONOS_validation is not installed");
    }
    const VkInstanceCreateInfo ici{.sType = VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO,
                                   .pApplicationInfo = &app,
                                   .enabledLayerCount = static_cast<std::uint32_t>(layers.size()),
                                   .ppEnabledLayerNames = layers.data()};
    VK_CHECK(vkCreateInstance(&ici, nullptr, &instance_));

    std::uint32_t count = 0;
    VK_CHECK(vkEnumeratePhysicalDevices(instance_, &count, nullptr));
    if (count == 0) throw GpuError("gpu::Context: no Vulkan physical device");
    std::vector<VkPhysicalDevice> devices(count);
    VK_CHECK(vkEnumeratePhysicalDevices(instance_, &count, devices.data()));

    std::string want = params.device;
    if (want.empty())
      if (const char* env = std::getenv("RESCAN_VK_DEVICE")) want = env;
    want = lower(want);
    int best = -1, best_rank = 1 << 20;
    std::string names;
    for (std::uint32_t i = 0; i < count; ++i) {
      VkPhysicalDeviceProperties p;
      vkGetPhysicalDeviceProperties(devices[i], &p);
      std::uint32_t fam = 0;
      bool g = false;
      if (!pickQueueFamily(devices[i], fam, g)) continue;
      names += (names.empty() ? "" : ", ") + std::string(p.deviceName);
      if (p.apiVersion < VK_API_VERSION_1_1) continue;
      if (!want.empty()) {
        if (lower(p.deviceName).find(want) == std::string::npos) continue;
        if (best < 0) best = static_cast<int>(i);  // first match in enumeration order
        continue;
      }
      const int rank = typeRank(p.deviceType);
      if (rank < best_rank) {
        best_rank = rank;
        best = static_cast<int>(i);
      }
    }
    if (best < 0)
      throw GpuError(want.empty() ? "gpu::Context: no Vulkan 1.1 device with a compute queue (found: " + names + ")"
                                  : "gpu::Context: no Vulkan device matches '" + want + "' (found: " + names + ")");
    physical_ = devices[static_cast<std::size_t>(best)];
    vkGetPhysicalDeviceProperties(physical_, &props_);
    vkGetPhysicalDeviceMemoryProperties(physical_, &mem_props_);
    name_ = props_.deviceName;
    pickQueueFamily(physical_, queue_family_, graphics_);

    VkPhysicalDeviceFeatures supported{};
    vkGetPhysicalDeviceFeatures(physical_, &supported);
    VkPhysicalDeviceFeatures enabled{};
    enabled.largePoints = supported.largePoints;  // point splats in render/
    enabled.shaderInt64 = supported.shaderInt64;
    const float priority = 1.0f;
    const VkDeviceQueueCreateInfo qci{.sType = VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO,
                                      .queueFamilyIndex = queue_family_,
                                      .queueCount = 1,
                                      .pQueuePriorities = &priority};
    const VkDeviceCreateInfo dci{.sType = VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO,
                                 .queueCreateInfoCount = 1,
                                 .pQueueCreateInfos = &qci,
                                 .pEnabledFeatures = &enabled};
    VK_CHECK(vkCreateDevice(physical_, &dci, nullptr, &device_));
    vkGetDeviceQueue(device_, queue_family_, 0, &queue_);
    const VkCommandPoolCreateInfo pci{.sType = VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO,
                                      .flags = VK_COMMAND_POOL_CREATE_TRANSIENT_BIT |
                                               VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT,
                                      .queueFamilyIndex = queue_family_};
    VK_CHECK(vkCreateCommandPool(device_, &pci, nullptr, &pool_));
    const VkPipelineCacheCreateInfo cci{.sType = VK_STRUCTURE_TYPE_PIPELINE_CACHE_CREATE_INFO};
    VK_CHECK(vkCreatePipelineCache(device_, &cci, nullptr, &cache_));
    log::info("gpu: using ", name_, isCpuDevice() ? " (CPU device)" : "",
              graphics_ ? "" : " (compute only, no graphics queue)");
  } catch (...) {
    destroy();
    throw;
  }
}

Context::~Context() { destroy(); }

void Context::destroy() noexcept {
  if (device_) {
    vkDeviceWaitIdle(device_);
    if (cache_) vkDestroyPipelineCache(device_, cache_, nullptr);
    if (pool_) vkDestroyCommandPool(device_, pool_, nullptr);
    vkDestroyDevice(device_, nullptr);
  }
  if (instance_) vkDestroyInstance(instance_, nullptr);
  cache_ = VK_NULL_HANDLE;
  pool_ = VK_NULL_HANDLE;
  device_ = VK_NULL_HANDLE;
  instance_ = VK_NULL_HANDLE;
}

std::uint32_t Context::findMemoryType(std::uint32_t type_bits, VkMemoryPropertyFlags want) const {
  for (std::uint32_t i = 0; i < mem_props_.memoryTypeCount; ++i)
    if ((type_bits & (1u << i)) && (mem_props_.memoryTypes[i].propertyFlags & want) == want) return i;
  throw GpuError("gpu::Context::findMemoryType: no memory type with flags " + std::to_string(want) + " on " + name_);
}

void Context::submit(const std::function<void(VkCommandBuffer)>& record) {
  std::lock_guard<std::mutex> guard(lock_->mutex);
  VkCommandBuffer cmd = VK_NULL_HANDLE;
  const VkCommandBufferAllocateInfo ai{.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO,
                                       .commandPool = pool_,
                                       .level = VK_COMMAND_BUFFER_LEVEL_PRIMARY,
                                       .commandBufferCount = 1};
  VK_CHECK(vkAllocateCommandBuffers(device_, &ai, &cmd));
  VkFence fence = VK_NULL_HANDLE;
  try {
    const VkCommandBufferBeginInfo bi{.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO,
                                      .flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT};
    VK_CHECK(vkBeginCommandBuffer(cmd, &bi));
    record(cmd);
    VK_CHECK(vkEndCommandBuffer(cmd));
    const VkFenceCreateInfo fci{.sType = VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    VK_CHECK(vkCreateFence(device_, &fci, nullptr, &fence));
    const VkSubmitInfo si{.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO, .commandBufferCount = 1, .pCommandBuffers = &cmd};
    VK_CHECK(vkQueueSubmit(queue_, 1, &si, fence));
    // Wait without a deadline in slices, so a lost device surfaces as an error instead of a hang.
    for (;;) {
      const VkResult r = vkWaitForFences(device_, 1, &fence, VK_TRUE, 1'000'000'000ull);
      if (r == VK_SUCCESS) break;
      if (r != VK_TIMEOUT) VK_CHECK(r);
    }
  } catch (...) {
    if (fence) vkDestroyFence(device_, fence, nullptr);
    vkFreeCommandBuffers(device_, pool_, 1, &cmd);
    throw;
  }
  vkDestroyFence(device_, fence, nullptr);
  vkFreeCommandBuffers(device_, pool_, 1, &cmd);
}

DeviceKind parseDeviceKind(std::string_view text) {
  if (text == "auto") return DeviceKind::kAuto;
  if (text == "cpu") return DeviceKind::kCpu;
  if (text == "vulkan") return DeviceKind::kVulkan;
  throw InvalidArgument("--device must be auto, cpu or vulkan, got '" + std::string(text) + "'");
}

std::string_view deviceKindName(DeviceKind kind) {
  switch (kind) {
    case DeviceKind::kAuto: return "auto";
    case DeviceKind::kCpu: return "cpu";
    case DeviceKind::kVulkan: return "vulkan";
  }
  return "auto";
}

std::unique_ptr<Context> openContext(DeviceKind kind, const ContextParams& params) {
  if (kind == DeviceKind::kCpu) return nullptr;
  if (kind == DeviceKind::kVulkan) return std::make_unique<Context>(params);
  try {
    return std::make_unique<Context>(params);
  } catch (const std::exception& e) {
    log::warn("no usable Vulkan device (", e.what(), "); using the CPU kernels");
    return nullptr;
  }
}

}  // namespace rescan::gpu
