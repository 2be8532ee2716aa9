#pragma once
// Internal to kernels/: the Vulkan side of a DeviceField (buffers and lazily created pipelines).
#include <memory>
#include <mutex>

#include "engine/gpu/buffer.h"
#include "engine/gpu/compute_pipeline.h"
#include "engine/gpu/context.h"
#include "kernels/propose/device_field.h"
#include "shaders/shared/nearest_field_layout.h"

namespace rescan::kernels {

struct DeviceFieldGpu {
  gpu::Context* ctx = nullptr;
  gpu::Buffer block_table;  // int32
  gpu::Buffer leaf_voxels;  // int32
  gpu::Buffer scan;         // PointNormal
  shaders::FieldHeader header{};
  std::mutex mutex;         // one dispatch at a time through this field's pipelines
  std::unique_ptr<gpu::ComputePipeline> score;
  std::unique_ptr<gpu::ComputePipeline> icp;

  // Per-kernel inputs and outputs reused across calls (grow-only). ComputePipeline caches descriptor
  // sets by VkBuffer handle, and a destroyed buffer's handle can be recycled for a new one (lavapipe
  // handles are pointers) while the cached set still holds the old range: so buffers are kept alive,
  // and whenever one must grow the pipeline (and with it its cache) is recreated.
  struct Scratch {
    gpu::Buffer object, poses, result;
  };
  Scratch score_io, icp_io;
};

// Makes `b` at least `bytes` large (host-visible); true when it was (re)allocated.
inline bool ensureCapacity(gpu::Context& ctx, gpu::Buffer& b, std::size_t bytes) {
  if (b.valid() && b.size() >= bytes) return false;
  std::size_t cap = b.valid() ? static_cast<std::size_t>(b.size()) * 2 : 4096;
  while (cap < bytes) cap *= 2;
  b = gpu::Buffer(ctx, cap, gpu::Memory::kHostVisible);
  return true;
}

}  // namespace rescan::kernels
