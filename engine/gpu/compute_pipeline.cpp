// gpu::ComputePipeline: shader module -> descriptor set layout (n storage buffers) -> pipeline layout
// (one push-constant range) -> compute pipeline. Descriptor sets are cached per buffer combination, so a
// kernel called repeatedly with the same buffers allocates nothing after the first call.
#include "engine/gpu/compute_pipeline.h"

#include <algorithm>
#include <utility>

#include "engine/core/error.h"
#include "engine/gpu/vk_check.h"

namespace rescan::gpu {

namespace {
VkDescriptorType descriptorType(VkFormat texel_format) {
  return texel_format == VK_FORMAT_UNDEFINED ? VK_DESCRIPTOR_TYPE_STORAGE_BUFFER : VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER;
}
}  // namespace

ComputePipeline::ComputePipeline(Context& ctx, std::span<const std::uint32_t> spirv, std::uint32_t bindings,
                                 std::uint32_t push_bytes, std::string name, std::span<const VkFormat> texel_formats)
    : ctx_(&ctx), name_(std::move(name)), bindings_(bindings), push_bytes_(push_bytes),
      texel_formats_(bindings, VK_FORMAT_UNDEFINED) {
  if (!texel_formats.empty() && texel_formats.size() != bindings)
    throw InvalidArgument("gpu::ComputePipeline(" + name_ + "): " + std::to_string(texel_formats.size()) +
                          " texel formats for " + std::to_string(bindings) + " bindings");
  std::copy(texel_formats.begin(), texel_formats.end(), texel_formats_.begin());
  // Invalid SPIR-V is undefined behaviour for a driver: check the magic number here.
  if (spirv.size() < 5 || spirv[0] != 0x07230203u)
    throw InvalidArgument("gpu::ComputePipeline(" + name_ + "): not a SPIR-V module (bad magic or too short)");
  if (push_bytes > ctx.properties().limits.maxPushConstantsSize || push_bytes % 4 != 0)
    throw InvalidArgument("gpu::ComputePipeline(" + name_ + "): push-constant size " + std::to_string(push_bytes) +
                          " is not a multiple of 4 within the device limit " +
                          std::to_string(ctx.properties().limits.maxPushConstantsSize));
  const VkDevice dev = ctx.device();
  try {
    const VkShaderModuleCreateInfo smci{.sType = VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO,
                                        .codeSize = spirv.size_bytes(),
                                        .pCode = spirv.data()};
    VK_CHECK(vkCreateShaderModule(dev, &smci, nullptr, &module_));
    std::vector<VkDescriptorSetLayoutBinding> b(bindings);
    for (std::uint32_t i = 0; i < bindings; ++i)
      b[i] = {.binding = i,
              .descriptorType = descriptorType(texel_formats_[i]),
              .descriptorCount = 1,
              .stageFlags = VK_SHADER_STAGE_COMPUTE_BIT};
    const VkDescriptorSetLayoutCreateInfo dslci{.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO,
                                                .bindingCount = bindings,
                                                .pBindings = b.data()};
    VK_CHECK(vkCreateDescriptorSetLayout(dev, &dslci, nullptr, &set_layout_));
    const VkPushConstantRange range{.stageFlags = VK_SHADER_STAGE_COMPUTE_BIT, .offset = 0, .size = push_bytes};
    const VkPipelineLayoutCreateInfo plci{.sType = VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO,
                                          .setLayoutCount = 1,
                                          .pSetLayouts = &set_layout_,
                                          .pushConstantRangeCount = push_bytes ? 1u : 0u,
                                          .pPushConstantRanges = push_bytes ? &range : nullptr};
    VK_CHECK(vkCreatePipelineLayout(dev, &plci, nullptr, &layout_));
    const VkComputePipelineCreateInfo cpci{
        .sType = VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO,
        .stage = {.sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO,
                  .stage = VK_SHADER_STAGE_COMPUTE_BIT,
                  .module = module_,
                  .pName = "main"},
        .layout = layout_};
    VK_CHECK(vkCreateComputePipelines(dev, ctx.pipelineCache(), 1, &cpci, nullptr, &pipeline_));
  } catch (const GpuError& e) {
    reset();
    throw GpuError("gpu::ComputePipeline(" + name_ + "): " + e.what());
  }
}

ComputePipeline::~ComputePipeline() { reset(); }

ComputePipeline::ComputePipeline(ComputePipeline&& o) noexcept { *this = std::move(o); }

ComputePipeline& ComputePipeline::operator=(ComputePipeline&& o) noexcept {
  if (this != &o) {
    reset();
    ctx_ = std::exchange(o.ctx_, nullptr);
    name_ = std::move(o.name_);
    bindings_ = std::exchange(o.bindings_, 0);
    push_bytes_ = std::exchange(o.push_bytes_, 0);
    texel_formats_ = std::move(o.texel_formats_);
    o.texel_formats_.clear();
    module_ = std::exchange(o.module_, VK_NULL_HANDLE);
    set_layout_ = std::exchange(o.set_layout_, VK_NULL_HANDLE);
    layout_ = std::exchange(o.layout_, VK_NULL_HANDLE);
    pipeline_ = std::exchange(o.pipeline_, VK_NULL_HANDLE);
    pools_ = std::move(o.pools_);
    o.pools_.clear();
    sets_ = std::move(o.sets_);
    o.sets_.clear();
    uses_ = std::exchange(o.uses_, 0);
  }
  return *this;
}

void ComputePipeline::reset() noexcept {
  if (!ctx_) return;
  const VkDevice dev = ctx_->device();
  for (VkDescriptorPool p : pools_) vkDestroyDescriptorPool(dev, p, nullptr);
  if (pipeline_) vkDestroyPipeline(dev, pipeline_, nullptr);
  if (layout_) vkDestroyPipelineLayout(dev, layout_, nullptr);
  if (set_layout_) vkDestroyDescriptorSetLayout(dev, set_layout_, nullptr);
  if (module_) vkDestroyShaderModule(dev, module_, nullptr);
  pools_.clear();
  sets_.clear();
  pipeline_ = VK_NULL_HANDLE;
  layout_ = VK_NULL_HANDLE;
  set_layout_ = VK_NULL_HANDLE;
  module_ = VK_NULL_HANDLE;
  uses_ = 0;
  ctx_ = nullptr;
}

VkDescriptorSet ComputePipeline::descriptorSet(std::span<const Buffer* const> buffers) {
  std::vector<std::uint64_t> key(buffers.size());
  for (std::size_t i = 0; i < buffers.size(); ++i) key[i] = buffers[i]->id();
  ++uses_;
  for (auto& c : sets_)
    if (c.buffers == key) {
      c.last_use = uses_;
      return c.set;
    }
  const VkDevice dev = ctx_->device();
  if (pools_.empty()) {
    // One pool for the cache's sets; sets are freed individually when evicted.
    const std::uint32_t n = bindings_ ? bindings_ : 1;
    const std::uint32_t texels = static_cast<std::uint32_t>(
        std::count_if(texel_formats_.begin(), texel_formats_.end(), [](VkFormat f) { return f != VK_FORMAT_UNDEFINED; }));
    const VkDescriptorPoolSize sizes[] = {
        {.type = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, .descriptorCount = static_cast<std::uint32_t>(kMaxCachedSets) * n},
        {.type = VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER,
         .descriptorCount = static_cast<std::uint32_t>(kMaxCachedSets) * (texels ? texels : 1)}};
    const VkDescriptorPoolCreateInfo dpci{.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO,
                                          .flags = VK_DESCRIPTOR_POOL_CREATE_FREE_DESCRIPTOR_SET_BIT,
                                          .maxSets = static_cast<std::uint32_t>(kMaxCachedSets),
                                          .poolSizeCount = 2,
                                          .pPoolSizes = sizes};
    VkDescriptorPool pool = VK_NULL_HANDLE;
    VK_CHECK(vkCreateDescriptorPool(dev, &dpci, nullptr, &pool));
    pools_.push_back(pool);
  }
  if (sets_.size() >= kMaxCachedSets) {
    // Evict the least recently used set. Submissions are synchronous, so it is no longer executing; a
    // single command buffer recording more than kMaxCachedSets buffer combinations is not supported.
    auto lru = std::min_element(sets_.begin(), sets_.end(),
                                [](const CachedSet& x, const CachedSet& y) { return x.last_use < y.last_use; });
    VK_CHECK(vkFreeDescriptorSets(dev, pools_.front(), 1, &lru->set));
    sets_.erase(lru);
  }
  const VkDescriptorSetAllocateInfo dsai{.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO,
                                         .descriptorPool = pools_.front(),
                                         .descriptorSetCount = 1,
                                         .pSetLayouts = &set_layout_};
  VkDescriptorSet set = VK_NULL_HANDLE;
  VK_CHECK(vkAllocateDescriptorSets(dev, &dsai, &set));
  std::vector<VkDescriptorBufferInfo> infos(buffers.size());
  std::vector<VkBufferView> views(buffers.size(), VK_NULL_HANDLE);
  std::vector<VkWriteDescriptorSet> writes(buffers.size());
  for (std::uint32_t i = 0; i < buffers.size(); ++i) {
    infos[i] = {.buffer = buffers[i]->handle(), .offset = 0, .range = VK_WHOLE_SIZE};
    views[i] = buffers[i]->texelView();
    const bool texel = texel_formats_[i] != VK_FORMAT_UNDEFINED;
    writes[i] = {.sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET,
                 .dstSet = set,
                 .dstBinding = i,
                 .descriptorCount = 1,
                 .descriptorType = descriptorType(texel_formats_[i]),
                 .pBufferInfo = texel ? nullptr : &infos[i],
                 .pTexelBufferView = texel ? &views[i] : nullptr};
  }
  vkUpdateDescriptorSets(dev, static_cast<std::uint32_t>(writes.size()), writes.data(), 0, nullptr);
  sets_.push_back({std::move(key), set, uses_});
  return set;
}

void ComputePipeline::record(VkCommandBuffer cmd, std::span<const Buffer* const> buffers, const void* push,
                             std::uint32_t gx, std::uint32_t gy, std::uint32_t gz) {
  if (!ctx_) throw InvalidArgument("gpu::ComputePipeline::record: empty pipeline");
  if (buffers.size() != bindings_)
    throw InvalidArgument("gpu::ComputePipeline(" + name_ + "): " + std::to_string(buffers.size()) +
                          " buffers given, " + std::to_string(bindings_) + " bindings declared");
  for (std::size_t i = 0; i < buffers.size(); ++i) {
    const Buffer* b = buffers[i];
    if (!b || !b->valid()) throw InvalidArgument("gpu::ComputePipeline(" + name_ + "): an empty buffer was bound");
    if (texel_formats_[i] != VK_FORMAT_UNDEFINED && b->texelFormat() != texel_formats_[i])
      throw InvalidArgument("gpu::ComputePipeline(" + name_ + "): binding " + std::to_string(i) +
                            " needs a texel view of format " + std::to_string(static_cast<int>(texel_formats_[i])));
  }
  const auto& lim = ctx_->properties().limits.maxComputeWorkGroupCount;
  if (gx == 0 || gy == 0 || gz == 0 || gx > lim[0] || gy > lim[1] || gz > lim[2])
    throw InvalidArgument("gpu::ComputePipeline(" + name_ + "): dispatch (" + std::to_string(gx) + ", " +
                          std::to_string(gy) + ", " + std::to_string(gz) + ") outside the device limits (" +
                          std::to_string(lim[0]) + ", " + std::to_string(lim[1]) + ", " + std::to_string(lim[2]) + ")");
  const VkDescriptorSet set = descriptorSet(buffers);
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline_);
  vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, layout_, 0, 1, &set, 0, nullptr);
  if (push_bytes_) {
    if (!push) throw InvalidArgument("gpu::ComputePipeline(" + name_ + "): push constants missing");
    vkCmdPushConstants(cmd, layout_, VK_SHADER_STAGE_COMPUTE_BIT, 0, push_bytes_, push);
  }
  vkCmdDispatch(cmd, gx, gy, gz);
}

void ComputePipeline::run(std::span<const Buffer* const> buffers, const void* push, std::uint32_t gx,
                          std::uint32_t gy, std::uint32_t gz) {
  if (!ctx_) throw InvalidArgument("gpu::ComputePipeline::run: empty pipeline");
  ctx_->submit([&](VkCommandBuffer cmd) {
    record(cmd, buffers, push, gx, gy, gz);
    computeBarrier(cmd);
  });
}

void computeBarrier(VkCommandBuffer cmd) {
  // Intent: results written by earlier dispatches are read by later dispatches, copies and the host.
  const VkMemoryBarrier barrier{.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER,
                                .srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT,
                                .dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT |
                                                 VK_ACCESS_TRANSFER_READ_BIT | VK_ACCESS_HOST_READ_BIT};
  vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
                       VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT |
                           VK_PIPELINE_STAGE_HOST_BIT,
                       0, 1, &barrier, 0, nullptr, 0, nullptr);
}

}  // namespace rescan::gpu
