// Host wrapper of icp_step.comp: one invocation per pose, per-pose float partials read back and widened to
// rescan::IcpSystem.
#include "kernels/propose/device_field_gpu.h"
#include "kernels/propose/icp_step.h"
#include "kernels/propose/kernel_inputs.h"
#include "shaders/icp_step.comp.spv.h"
#include "shaders/shared/icp_step_layout.h"

namespace rescan::kernels {

namespace {
// The field and the object are texel buffers (shaders/shared/nearest_field_lookup.h), poses and sums storage buffers.
constexpr VkFormat kIcpFormats[ICP_BINDING_COUNT] = {FIELD_TEXEL_FORMAT_INT, FIELD_TEXEL_FORMAT_INT, FIELD_TEXEL_FORMAT_VEC4,
                                                     FIELD_TEXEL_FORMAT_VEC4, VK_FORMAT_UNDEFINED, VK_FORMAT_UNDEFINED};
const gpu::KernelSpec kIcpKernel{kIcpStepCompSpv, ICP_BINDING_COUNT, sizeof(shaders::IcpPush), "icp_step", kIcpFormats};
}

std::vector<IcpSystem> icpSystemsGpu(const DeviceField& dfield, const PointCloud& object, std::span<const Pose> poses,
                                     std::span<const Vec3d> pivots, const IcpCorrespondenceParams& params) {
  DeviceFieldGpu* g = dfield.gpuState();
  if (!g) throw InvalidArgument("icpSystemsGpu: the field was not uploaded to a Vulkan context");
  detail::checkIcpInputs(object, poses, pivots, ICP_MAX_POINTS);
  std::vector<IcpSystem> out(poses.size());
  if (object.empty() || poses.empty()) return out;

  const std::vector<shaders::PointNormal> pts = detail::toPointNormals(object);
  std::vector<shaders::PoseRows> rows(poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) rows[i] = detail::toPoseRows(poses[i], pivots[i]);

  const detail::PoseDispatch d = detail::poseDispatch(poses.size(), ICP_WORKGROUP);
  shaders::IcpPush push{};
  push.field = g->header;
  push.params0 = {params.max_dist, detail::cosDegrees(params.max_normal_deg), params.unsigned_normals ? 1.0f : 0.0f, 0.f};
  push.pose_count = static_cast<std::uint32_t>(poses.size());
  push.point_count = static_cast<std::uint32_t>(object.size());
  push.groups_x = d.gx;

  std::vector<shaders::IcpPartial> parts(poses.size());
  const auto field = g->fieldBindings();
  const gpu::KernelBinding bindings[] = {field[0], field[1], field[2],
                                         gpu::KernelBinding::in<shaders::PointNormal>(ICP_BINDING_OBJECT, pts),
                                         gpu::KernelBinding::in<shaders::PoseRows>(ICP_BINDING_POSES, rows),
                                         gpu::KernelBinding::out<shaders::IcpPartial>(ICP_BINDING_OUT, parts)};
  g->icp.launch(*g->ctx, kIcpKernel, bindings, &push, d.gx, d.gy);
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
