// gpu::Buffer: one VkBuffer with its own VkDeviceMemory (few, large buffers: no sub-allocator needed).
// Device-local memory that is also host-visible (lavapipe, unified memory, resizable BAR) is mapped
// directly; otherwise transfers go through a temporary host-visible staging buffer.
#include "engine/gpu/buffer.h"

#include <atomic>
#include <cstring>
#include <string>
#include <utility>

#include "engine/core/error.h"
#include "engine/gpu/vk_check.h"

namespace rescan::gpu {

namespace {
std::atomic<std::uint64_t> next_id{1};
constexpr VkBufferUsageFlags kUsage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT |
                                      VK_BUFFER_USAGE_TRANSFER_DST_BIT | VK_BUFFER_USAGE_VERTEX_BUFFER_BIT |
                                      VK_BUFFER_USAGE_INDEX_BUFFER_BIT | VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT;
}

Buffer::Buffer(Context& ctx, VkDeviceSize bytes, Memory memory) : ctx_(&ctx), id_(next_id++), size_(bytes) {
  if (bytes == 0) throw InvalidArgument("gpu::Buffer: size must be > 0");
  const VkDevice dev = ctx.device();
  try {
    const VkBufferCreateInfo bci{.sType = VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO,
                                 .size = bytes,
                                 .usage = kUsage,
                                 .sharingMode = VK_SHARING_MODE_EXCLUSIVE};
    VK_CHECK(vkCreateBuffer(dev, &bci, nullptr, &buffer_));
    VkMemoryRequirements req;
    vkGetBufferMemoryRequirements(dev, buffer_, &req);
    std::uint32_t type = 0;
    if (memory == Memory::kHostVisible) {
      type = ctx.findMemoryType(req.memoryTypeBits, VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT);
    } else {
      try {  // device-local and mappable first (no staging), then plain device-local
        type = ctx.findMemoryType(req.memoryTypeBits, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT |
                                                          VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT |
                                                          VK_MEMORY_PROPERTY_HOST_COHERENT_BIT);
      } catch (const GpuError&) {
        type = ctx.findMemoryType(req.memoryTypeBits, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
      }
    }
    const VkMemoryAllocateInfo mai{.sType = VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO,
                                   .allocationSize = req.size,
                                   .memoryTypeIndex = type};
    VK_CHECK(vkAllocateMemory(dev, &mai, nullptr, &memory_));
    VK_CHECK(vkBindBufferMemory(dev, buffer_, memory_, 0));
    const VkMemoryPropertyFlags flags = ctx.memoryProperties().memoryTypes[type].propertyFlags;
    if ((flags & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT) && (flags & VK_MEMORY_PROPERTY_HOST_COHERENT_BIT))
      VK_CHECK(vkMapMemory(dev, memory_, 0, VK_WHOLE_SIZE, 0, &mapped_));
  } catch (...) {
    reset();
    throw;
  }
}

Buffer::~Buffer() { reset(); }

Buffer::Buffer(Buffer&& o) noexcept
    : ctx_(std::exchange(o.ctx_, nullptr)),
      id_(std::exchange(o.id_, 0)),
      buffer_(std::exchange(o.buffer_, VK_NULL_HANDLE)),
      memory_(std::exchange(o.memory_, VK_NULL_HANDLE)),
      size_(std::exchange(o.size_, 0)),
      mapped_(std::exchange(o.mapped_, nullptr)),
      view_(std::exchange(o.view_, VK_NULL_HANDLE)),
      view_format_(std::exchange(o.view_format_, VK_FORMAT_UNDEFINED)) {}

Buffer& Buffer::operator=(Buffer&& o) noexcept {
  if (this != &o) {
    reset();
    ctx_ = std::exchange(o.ctx_, nullptr);
    id_ = std::exchange(o.id_, 0);
    buffer_ = std::exchange(o.buffer_, VK_NULL_HANDLE);
    memory_ = std::exchange(o.memory_, VK_NULL_HANDLE);
    size_ = std::exchange(o.size_, 0);
    mapped_ = std::exchange(o.mapped_, nullptr);
    view_ = std::exchange(o.view_, VK_NULL_HANDLE);
    view_format_ = std::exchange(o.view_format_, VK_FORMAT_UNDEFINED);
  }
  return *this;
}

void Buffer::reset() noexcept {
  if (!ctx_) return;
  const VkDevice dev = ctx_->device();
  if (view_) vkDestroyBufferView(dev, view_, nullptr);
  if (mapped_) vkUnmapMemory(dev, memory_);
  if (buffer_) vkDestroyBuffer(dev, buffer_, nullptr);
  if (memory_) vkFreeMemory(dev, memory_, nullptr);
  mapped_ = nullptr;
  view_ = VK_NULL_HANDLE;
  view_format_ = VK_FORMAT_UNDEFINED;
  buffer_ = VK_NULL_HANDLE;
  memory_ = VK_NULL_HANDLE;
  size_ = 0;
  ctx_ = nullptr;
}

namespace {
void checkRange(const char* fn, std::size_t bytes, std::size_t offset, VkDeviceSize size) {
  if (offset > size || bytes > size - offset)
    throw InvalidArgument(std::string("gpu::Buffer::") + fn + ": range [" + std::to_string(offset) + ", " +
                          std::to_string(offset + bytes) + ") outside a buffer of " + std::to_string(size) + " bytes");
}
}  // namespace

void Buffer::upload(const void* data, std::size_t bytes, std::size_t offset) {
  if (!valid()) throw InvalidArgument("gpu::Buffer::upload: empty buffer");
  checkRange("upload", bytes, offset, size_);
  if (bytes == 0) return;
  if (mapped_) {
    std::memcpy(static_cast<char*>(mapped_) + offset, data, bytes);
    return;
  }
  Buffer staging(*ctx_, bytes, Memory::kHostVisible);
  staging.upload(data, bytes);
  ctx_->submit([&](VkCommandBuffer cmd) {
    const VkBufferCopy region{.srcOffset = 0, .dstOffset = offset, .size = bytes};
    vkCmdCopyBuffer(cmd, staging.handle(), buffer_, 1, &region);
  });
}

void Buffer::download(void* out, std::size_t bytes, std::size_t offset) const {
  if (!valid()) throw InvalidArgument("gpu::Buffer::download: empty buffer");
  checkRange("download", bytes, offset, size_);
  if (bytes == 0) return;
  if (mapped_) {
    std::memcpy(out, static_cast<const char*>(mapped_) + offset, bytes);
    return;
  }
  Buffer staging(*ctx_, bytes, Memory::kHostVisible);
  ctx_->submit([&](VkCommandBuffer cmd) {
    const VkBufferCopy region{.srcOffset = offset, .dstOffset = 0, .size = bytes};
    vkCmdCopyBuffer(cmd, buffer_, staging.handle(), 1, &region);
  });
  staging.download(out, bytes);
}

void Buffer::fill(std::uint32_t value) {
  if (!valid()) throw InvalidArgument("gpu::Buffer::fill: empty buffer");
  ctx_->submit([&](VkCommandBuffer cmd) { vkCmdFillBuffer(cmd, buffer_, 0, VK_WHOLE_SIZE, value); });
}

namespace {
std::size_t texelBytes(VkFormat format) {
  switch (format) {
    case VK_FORMAT_R32_SINT:
    case VK_FORMAT_R32_UINT:
    case VK_FORMAT_R32_SFLOAT:
      return 4;
    case VK_FORMAT_R32G32B32A32_SINT:
    case VK_FORMAT_R32G32B32A32_UINT:
    case VK_FORMAT_R32G32B32A32_SFLOAT:
      return 16;
    default:
      throw InvalidArgument("gpu::Buffer::makeTexelView: unsupported format " + std::to_string(static_cast<int>(format)));
  }
}
}  // namespace

void Buffer::makeTexelView(VkFormat format) {
  if (!valid()) throw InvalidArgument("gpu::Buffer::makeTexelView: empty buffer");
  const std::size_t texel = texelBytes(format);
  const VkDeviceSize texels = size_ / texel;
  if (texels == 0 || texels > ctx_->properties().limits.maxTexelBufferElements)
    throw GpuError("gpu::Buffer::makeTexelView: " + std::to_string(texels) + " texels of " + std::to_string(texel) +
                   " bytes, the device allows 1 to " + std::to_string(ctx_->properties().limits.maxTexelBufferElements));
  if (view_) throw InvalidArgument("gpu::Buffer::makeTexelView: the buffer has a view already");
  const VkDevice dev = ctx_->device();
  const VkBufferViewCreateInfo ci{.sType = VK_STRUCTURE_TYPE_BUFFER_VIEW_CREATE_INFO,
                                  .buffer = buffer_,
                                  .format = format,
                                  .offset = 0,
                                  .range = texels * texel};
  VK_CHECK(vkCreateBufferView(dev, &ci, nullptr, &view_));
  view_format_ = format;
}

}  // namespace rescan::gpu
