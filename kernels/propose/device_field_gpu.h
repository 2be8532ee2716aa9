#pragma once
// Internal to kernels/: the Vulkan side of a DeviceField (the field's resident buffers and one launcher
// per field kernel).
#include <array>

#include "engine/gpu/buffer.h"
#include "engine/gpu/compute_pipeline.h"
#include "engine/gpu/context.h"
#include "engine/gpu/kernel_launch.h"
#include "kernels/propose/device_field.h"
#include "shaders/shared/nearest_field_layout.h"

namespace rescan::kernels {

struct DeviceFieldGpu {
  gpu::Context* ctx = nullptr;
  gpu::Buffer block_table;  // int32
  gpu::Buffer leaf_voxels;  // int32
  gpu::Buffer scan;         // PointNormal
  shaders::FieldHeader header{};
  // Pipelines and scratch buffers of score_poses and icp_step, created on first use and reused.
  gpu::KernelLauncher score;
  gpu::KernelLauncher icp;

  // The bindings every field kernel starts with (FIELD_BINDING_*, nearest_field_layout.h).
  std::array<gpu::KernelBinding, 3> fieldBindings() const {
    return {gpu::KernelBinding::bound(FIELD_BINDING_BLOCK_TABLE, block_table),
            gpu::KernelBinding::bound(FIELD_BINDING_LEAF_VOXELS, leaf_voxels),
            gpu::KernelBinding::bound(FIELD_BINDING_SCAN, scan)};
  }
};

namespace detail {

// Workgroups of one invocation per pose, `group` poses a workgroup, laid out in two dimensions (x at
// most 65535 groups); the shaders recover the pose as gl_GlobalInvocationID.x + gl_WorkGroupID.y * gx * group.
struct PoseDispatch {
  std::uint32_t gx = 1, gy = 1;
};
inline PoseDispatch poseDispatch(std::size_t poses, std::uint32_t group) {
  const std::uint32_t n = gpu::groupsFor(poses, group);  // at least 1
  const std::uint32_t x = n < 65535u ? n : 65535u;
  return {x, (n + x - 1) / x};
}

}  // namespace detail

}  // namespace rescan::kernels
