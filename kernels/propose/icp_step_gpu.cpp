// Host wrapper of icp_step.comp: one invocation per pose, per-pose float partials read back and widened to
// rescan::IcpSystem.
#include <cmath>
#include <numbers>
#include <string>

#include "kernels/propose/device_field_gpu.h"
#include "kernels/propose/icp_step.h"
#include "kernels/propose/kernel_inputs.h"
#include "shaders/icp_step.comp.spv.h"
#include "shaders/shared/icp_step_layout.h"

namespace rescan::kernels {

std::vector<IcpSystem> icpSystemsGpu(const DeviceField& dfield, const PointCloud& object, std::span<const Pose> poses,
                                     std::span<const Vec3d> pivots, const IcpCorrespondenceParams& params) {
  DeviceFieldGpu* g = dfield.gpuState();
  if (!g) throw InvalidArgument("icpSystemsGpu: the field was not uploaded to a Vulkan context");
  detail::checkObject("icpSystems", object, std::size_t{1} << 24);
  detail::checkPoses("icpSystems", poses);
  if (pivots.size() != poses.size())
    throw InvalidArgument("icpSystems: " + std::to_string(pivots.size()) + " pivots for " + std::to_string(poses.size()) + " poses");
  std::vector<IcpSystem> out(poses.size());
  if (object.empty() || poses.empty()) return out;
  gpu::Context& ctx = *g->ctx;
  const std::vector<shaders::PointNormal> pts = detail::toPointNormals(object);
  std::vector<shaders::PoseRows> rows(poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) rows[i] = detail::toPoseRows(poses[i], pivots[i]);

  shaders::IcpPush push{};
  push.field = g->header;
  push.params0 = {params.max_dist, std::cos(params.max_normal_deg * std::numbers::pi_v<float> / 180.0f),
                  params.unsigned_normals ? 1.0f : 0.0f, 0.f};
  push.pose_count = static_cast<std::uint32_t>(poses.size());
  push.point_count = static_cast<std::uint32_t>(object.size());
  std::uint32_t gx = 1, gy = 1;
  detail::dispatchShape(gpu::groupsFor(poses.size(), ICP_WORKGROUP), gx, gy);
  push.groups_x = gx;
  std::vector<shaders::IcpPartial> parts;
  {
    std::lock_guard<std::mutex> lock(g->mutex);
    auto& io = g->icp_io;
    bool grown = ensureCapacity(ctx, io.object, pts.size() * sizeof(pts[0]));
    grown = ensureCapacity(ctx, io.poses, rows.size() * sizeof(rows[0])) || grown;
    grown = ensureCapacity(ctx, io.result, poses.size() * sizeof(shaders::IcpPartial)) || grown;
    if (grown) g->icp.reset();
    io.object.upload(pts.data(), pts.size() * sizeof(pts[0]));
    io.poses.upload(rows.data(), rows.size() * sizeof(rows[0]));
    if (!g->icp)
      g->icp = std::make_unique<gpu::ComputePipeline>(ctx, std::span<const std::uint32_t>(kIcpStepCompSpv), 6,
                                                      static_cast<std::uint32_t>(sizeof(push)), "icp_step");
    const gpu::Buffer* bufs[6] = {&g->block_table, &g->leaf_voxels, &g->scan, &io.object, &io.poses, &io.result};
    g->icp->run(bufs, &push, gx, gy);
    parts = io.result.download<shaders::IcpPartial>(poses.size());
  }
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const shaders::vec4* a = parts[i].a;
    for (int k = 0; k < 4; ++k) {
      out[i].v[static_cast<std::size_t>(4 * k + 0)] = a[k].x;
      out[i].v[static_cast<std::size_t>(4 * k + 1)] = a[k].y;
      out[i].v[static_cast<std::size_t>(4 * k + 2)] = a[k].z;
      out[i].v[static_cast<std::size_t>(4 * k + 3)] = a[k].w;
    }
  }
  return out;
}

std::vector<IcpSystem> icpSystems(const DeviceField& field, const PointCloud& object, std::span<const Pose> poses,
                                  std::span<const Vec3d> pivots, const IcpCorrespondenceParams& params) {
  return field.gpuState() ? icpSystemsGpu(field, object, poses, pivots, params)
                          : icpSystemsCpu(field, object, poses, pivots, params);
}

}  // namespace rescan::kernels
