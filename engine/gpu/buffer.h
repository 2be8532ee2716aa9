#pragma once
// Move-only storage buffer borrowing a Context. Two kinds of memory:
//   kHostVisible: host-visible, coherent (parameters, results read back, small inputs);
//   kDeviceLocal: device-local (large read-only inputs); upload/download go through a staging buffer.
#include <vulkan/vulkan.h>

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "engine/gpu/context.h"

namespace rescan::gpu {

enum class Memory { kHostVisible, kDeviceLocal };

class Buffer {
 public:
  Buffer() = default;
  // `bytes` > 0. Usage always includes storage and transfer src/dst. Throws GpuError.
  Buffer(Context& ctx, VkDeviceSize bytes, Memory memory = Memory::kHostVisible);
  ~Buffer();
  Buffer(Buffer&& o) noexcept;
  Buffer& operator=(Buffer&& o) noexcept;
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;

  // A buffer holding a copy of `data` (at least 4 bytes are allocated, so an empty span is valid).
  template <typename T>
  static Buffer fromSpan(Context& ctx, std::span<const T> data, Memory memory = Memory::kDeviceLocal) {
    Buffer b(ctx, data.size_bytes() > 0 ? data.size_bytes() : 4, memory);
    if (!data.empty()) b.upload(data.data(), data.size_bytes());
    return b;
  }

  // Copies `bytes` from host memory to [offset, offset + bytes). Throws InvalidArgument when out of range.
  void upload(const void* data, std::size_t bytes, std::size_t offset = 0);
  void download(void* out, std::size_t bytes, std::size_t offset = 0) const;
  template <typename T>
  std::vector<T> download(std::size_t count, std::size_t offset_elements = 0) const {
    std::vector<T> out(count);
    if (count) download(out.data(), count * sizeof(T), offset_elements * sizeof(T));
    return out;
  }
  // Fills the whole buffer with a 32-bit pattern (vkCmdFillBuffer).
  void fill(std::uint32_t value);

  // Makes the buffer readable as a uniform texel buffer (GLSL samplerBuffer / isamplerBuffer, texelFetch)
  // of `format` over its whole size; once per buffer (descriptor sets are cached by id(), so a view never
  // changes under one; InvalidArgument the second time). Throws GpuError, also when the buffer holds
  // more texels than the device's maxTexelBufferElements. On llvmpipe a texelFetch at lane-varying
  // coordinates is one vector gather, where a storage-buffer load is a loop over the lanes
  // (docs/propose.md, "Kernels").
  void makeTexelView(VkFormat format);
  VkBufferView texelView() const { return view_; }
  VkFormat texelFormat() const { return view_format_; }

  VkBuffer handle() const { return buffer_; }
  // Unique for the life of the process (never reused, unlike Vulkan handles); kept across moves.
  std::uint64_t id() const { return id_; }
  VkDeviceSize size() const { return size_; }
  bool valid() const { return buffer_ != VK_NULL_HANDLE; }

 private:
  Context* ctx_ = nullptr;
  std::uint64_t id_ = 0;
  VkBuffer buffer_ = VK_NULL_HANDLE;
  VkDeviceMemory memory_ = VK_NULL_HANDLE;
  VkDeviceSize size_ = 0;
  void* mapped_ = nullptr;  // host-visible buffers stay mapped
  VkBufferView view_ = VK_NULL_HANDLE;
  VkFormat view_format_ = VK_FORMAT_UNDEFINED;
  void reset() noexcept;
};

}  // namespace rescan::gpu
