#include "engine/gpu/kernel_launch.h"

#include <string>

#include "engine/core/error.h"

namespace rescan::gpu {

namespace {

// Makes `b` at least `bytes` large (host-visible): 4 KiB at first, doubled until it fits.
// A texel view of `texel_format` (VK_FORMAT_UNDEFINED: none) is made with each new buffer.
void ensureCapacity(Context& ctx, Buffer& b, std::size_t bytes, VkFormat texel_format) {
  if (b.valid() && b.size() >= bytes) return;
  std::size_t cap = b.valid() ? static_cast<std::size_t>(b.size()) * 2 : 4096;
  while (cap < bytes) cap *= 2;
  b = Buffer(ctx, cap, Memory::kHostVisible);
  if (texel_format != VK_FORMAT_UNDEFINED) b.makeTexelView(texel_format);
}

}  // namespace

void KernelLauncher::launch(Context& ctx, const KernelSpec& spec, std::span<const KernelBinding> bindings,
                            const void* push, std::uint32_t gx, std::uint32_t gy, std::uint32_t gz) {
  const std::string who = std::string("gpu::KernelLauncher(") + spec.name + "): ";
  if (bindings.size() != spec.bindings)
    throw InvalidArgument(who + std::to_string(bindings.size()) + " bindings given, " + std::to_string(spec.bindings) +
                          " declared");
  std::vector<const Buffer*> bound(spec.bindings, nullptr);
  std::vector<bool> seen(spec.bindings, false);
  for (const KernelBinding& b : bindings) {
    if (b.binding >= spec.bindings || seen[b.binding])
      throw InvalidArgument(who + "binding " + std::to_string(b.binding) + " is out of range or given twice");
    seen[b.binding] = true;
    if (b.kind == KernelBinding::Kind::kResident && !b.resident)
      throw InvalidArgument(who + "binding " + std::to_string(b.binding) + " has no buffer");
  }

  if (!spec.texel_formats.empty() && spec.texel_formats.size() != spec.bindings)
    throw InvalidArgument(who + std::to_string(spec.texel_formats.size()) + " texel formats for " +
                          std::to_string(spec.bindings) + " bindings");
  std::lock_guard<std::mutex> lock(mutex_);
  scratch_.resize(spec.bindings);
  // ComputePipeline caches descriptor sets by Buffer::id, which is never reused: a grown (new) scratch
  // buffer gets a fresh set, so the pipeline is kept across growth.
  for (const KernelBinding& b : bindings) {
    if (b.kind == KernelBinding::Kind::kResident) {
      bound[b.binding] = b.resident;
      continue;
    }
    Buffer& s = scratch_[b.binding];
    ensureCapacity(ctx, s, b.bytes, spec.texel_formats.empty() ? VK_FORMAT_UNDEFINED : spec.texel_formats[b.binding]);
    if (b.kind == KernelBinding::Kind::kInput) s.upload(b.input, b.bytes);
    bound[b.binding] = &s;
  }
  if (!pipeline_)
    pipeline_ = std::make_unique<ComputePipeline>(ctx, spec.spirv, spec.bindings, spec.push_bytes, spec.name,
                                                  spec.texel_formats);
  else if (pipeline_->name() != spec.name)
    throw InvalidArgument(who + "this launcher runs " + pipeline_->name());
  pipeline_->run(bound, push, gx, gy, gz);
  for (const KernelBinding& b : bindings)
    if (b.kind == KernelBinding::Kind::kOutput) scratch_[b.binding].download(b.output, b.bytes);
}

}  // namespace rescan::gpu
