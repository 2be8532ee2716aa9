#pragma once
// Move-only compute pipeline from embedded SPIR-V (shaders/<name>.comp.spv.h), with `bindings` storage
// buffers at set 0, bindings 0..n-1, and a push-constant block of `push_bytes` (<= 128).
#include <vulkan/vulkan.h>

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "engine/gpu/buffer.h"
#include "engine/gpu/context.h"

namespace rescan::gpu {

class ComputePipeline {
 public:
  ComputePipeline() = default;
  // Throws GpuError (naming `name`) when the module or pipeline cannot be created. `texel_formats`, where
  // given, has one entry per binding: VK_FORMAT_UNDEFINED for a storage buffer, else the binding is a
  // uniform texel buffer of that format and its buffer must carry a view of it (Buffer::makeTexelView).
  ComputePipeline(Context& ctx, std::span<const std::uint32_t> spirv, std::uint32_t bindings,
                  std::uint32_t push_bytes, std::string name, std::span<const VkFormat> texel_formats = {});
  ~ComputePipeline();
  ComputePipeline(ComputePipeline&& o) noexcept;
  ComputePipeline& operator=(ComputePipeline&& o) noexcept;
  ComputePipeline(const ComputePipeline&) = delete;
  ComputePipeline& operator=(const ComputePipeline&) = delete;

  // Records bind, push constants and vkCmdDispatch(groups_x, groups_y, groups_z) into `cmd`.
  // `buffers` are bound in order to bindings 0..n-1 (exactly `bindings` of them). Descriptor sets are
  // cached per buffer combination (by Buffer::id, never reused, so a new buffer at a recycled VkBuffer
  // handle never meets a stale set); at most kMaxCachedSets are kept, the least recently used freed first.
  void record(VkCommandBuffer cmd, std::span<const Buffer* const> buffers, const void* push,
              std::uint32_t groups_x, std::uint32_t groups_y = 1, std::uint32_t groups_z = 1);
  // One submission: record + submit + wait.
  void run(std::span<const Buffer* const> buffers, const void* push, std::uint32_t groups_x,
           std::uint32_t groups_y = 1, std::uint32_t groups_z = 1);

  const std::string& name() const { return name_; }

 private:
  Context* ctx_ = nullptr;
  std::string name_;
  std::uint32_t bindings_ = 0;
  std::uint32_t push_bytes_ = 0;
  std::vector<VkFormat> texel_formats_;  // per binding; VK_FORMAT_UNDEFINED: storage buffer
  VkShaderModule module_ = VK_NULL_HANDLE;
  VkDescriptorSetLayout set_layout_ = VK_NULL_HANDLE;
  VkPipelineLayout layout_ = VK_NULL_HANDLE;
  VkPipeline pipeline_ = VK_NULL_HANDLE;
  std::vector<VkDescriptorPool> pools_;
  static constexpr std::size_t kMaxCachedSets = 64;
  struct CachedSet {
    std::vector<std::uint64_t> buffers;  // Buffer::id of each binding
    VkDescriptorSet set;
    std::uint64_t last_use;
  };
  std::vector<CachedSet> sets_;
  std::uint64_t uses_ = 0;
  VkDescriptorSet descriptorSet(std::span<const Buffer* const> buffers);
  void reset() noexcept;
};

// Makes shader writes of earlier dispatches visible to later dispatches and to transfers/host reads.
void computeBarrier(VkCommandBuffer cmd);

// Number of workgroups of `group_size` that cover `n` items (at least 1).
inline std::uint32_t groupsFor(std::uint64_t n, std::uint32_t group_size) {
  const std::uint64_t g = (n + group_size - 1) / group_size;
  return static_cast<std::uint32_t>(g == 0 ? 1 : g);
}

}  // namespace rescan::gpu
