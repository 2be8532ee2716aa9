#include "kernels/propose/device_field.h"

#include <algorithm>
#include <span>
#include <vector>

#include "kernels/propose/device_field_gpu.h"

namespace rescan::kernels {

std::string deviceName(const gpu::Context* ctx) { return ctx ? ctx->deviceName() : std::string("cpu"); }

DeviceField::DeviceField(gpu::Context* ctx, const NearestField& field) : ctx_(ctx), field_(&field) {
  field.validate();
  if (!ctx) return;
  auto g = std::make_unique<DeviceFieldGpu>();
  g->ctx = ctx;
  // The kernels read block 0, leaf 0 and scan point 0 unconditionally and discard them where the lookup
  // misses (shaders/shared/nearest_field_lookup.h), so each array holds at least that entry: an empty
  // field gets a missing block, a leaf of missing voxels and a zero point.
  const std::vector<std::int32_t> no_block{-1}, no_leaf(kNearestFieldLeafVoxels, -1);
  g->block_table = gpu::Buffer::fromSpan(*ctx, std::span<const std::int32_t>(field.block_table.empty() ? no_block : field.block_table));
  g->leaf_voxels = gpu::Buffer::fromSpan(*ctx, std::span<const std::int32_t>(field.leaf_voxels.empty() ? no_leaf : field.leaf_voxels));
  std::vector<shaders::PointNormal> pts(std::max<std::size_t>(field.points.size(), 1));
  for (std::size_t i = 0; i < field.points.size(); ++i) {
    const auto& p = field.points[i];
    const auto& n = field.normals[i];
    pts[i] = {{p[0], p[1], p[2], 0.f}, {n[0], n[1], n[2], 0.f}};
  }
  g->scan = gpu::Buffer::fromSpan(*ctx, std::span<const shaders::PointNormal>(pts));
  g->block_table.makeTexelView(FIELD_TEXEL_FORMAT_INT);
  g->leaf_voxels.makeTexelView(FIELD_TEXEL_FORMAT_INT);
  g->scan.makeTexelView(FIELD_TEXEL_FORMAT_VEC4);
  g->header.origin_inv = {field.origin.x(), field.origin.y(), field.origin.z(), 1.0f / field.voxel};
  g->header.dims = {field.dims[0], field.dims[1], field.dims[2], 0};
  gpu_ = std::move(g);
}

DeviceField::~DeviceField() = default;
DeviceField::DeviceField(DeviceField&&) noexcept = default;
DeviceField& DeviceField::operator=(DeviceField&&) noexcept = default;

}  // namespace rescan::kernels
