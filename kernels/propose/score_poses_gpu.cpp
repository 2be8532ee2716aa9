// Host wrapper of score_poses.comp: uploads the object and the poses, one invocation per pose, reads back
// the per-pose fixed-point sums.
#include "kernels/propose/device_field_gpu.h"
#include "kernels/propose/kernel_inputs.h"
#include "kernels/propose/score_poses.h"
#include "shaders/score_poses.comp.spv.h"
#include "shaders/shared/score_poses_layout.h"

namespace rescan::kernels {

namespace {
// The field and the object are texel buffers (shaders/shared/nearest_field_lookup.h), poses and sums storage buffers.
constexpr VkFormat kScoreFormats[SCORE_BINDING_COUNT] = {FIELD_TEXEL_FORMAT_INT, FIELD_TEXEL_FORMAT_INT, FIELD_TEXEL_FORMAT_VEC4,
                                                         FIELD_TEXEL_FORMAT_VEC4, VK_FORMAT_UNDEFINED, VK_FORMAT_UNDEFINED};
const gpu::KernelSpec kScoreKernel{kScorePosesCompSpv, SCORE_BINDING_COUNT, sizeof(shaders::ScorePush), "score_poses",
                                   kScoreFormats};
}

std::vector<double> scorePosesGpu(const DeviceField& dfield, const PointCloud& object, std::span<const Pose> poses,
                                  const ScoreParams& params) {
  DeviceFieldGpu* g = dfield.gpuState();
  if (!g) throw InvalidArgument("scorePosesGpu: the field was not uploaded to a Vulkan context");
  detail::checkObject("scorePoses", object, SCORE_MAX_POINTS);
  detail::checkPoses("scorePoses", poses);
  std::vector<double> out(poses.size(), 0.0);
  if (object.empty() || poses.empty()) return out;

  const std::vector<shaders::PointNormal> pts = detail::toPointNormals(object);
  std::vector<shaders::PoseRows> rows(poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) rows[i] = detail::toPoseRows(poses[i]);

  const detail::PoseDispatch d = detail::poseDispatch(poses.size(), SCORE_WORKGROUP);
  shaders::ScorePush push{};
  push.field = g->header;
  push.params0 = {params.max_dist, detail::cosDegrees(params.max_normal_deg),
                  1.0f / (2.0f * params.sigma_dist * params.sigma_dist),
                  1.0f / (2.0f * params.sigma_normal * params.sigma_normal)};
  push.params1 = {params.weight_normal, params.weight_dist, params.variant == ScoreVariant::kPointToPlane ? 1.0f : 0.0f,
                  params.unsigned_normals ? 1.0f : 0.0f};
  push.pose_count = static_cast<std::uint32_t>(poses.size());
  push.point_count = static_cast<std::uint32_t>(object.size());
  push.groups_x = d.gx;

  std::vector<std::uint32_t> sums(poses.size());
  const auto field = g->fieldBindings();
  const gpu::KernelBinding bindings[] = {field[0], field[1], field[2],
                                         gpu::KernelBinding::in<shaders::PointNormal>(SCORE_BINDING_OBJECT, pts),
                                         gpu::KernelBinding::in<shaders::PoseRows>(SCORE_BINDING_POSES, rows),
                                         gpu::KernelBinding::out<std::uint32_t>(SCORE_BINDING_OUT, sums)};
  g->score.launch(*g->ctx, kScoreKernel, bindings, &push, d.gx, d.gy);
  for (std::size_t i = 0; i < poses.size(); ++i)
    out[i] = static_cast<double>(sums[i]) / SCORE_FIXED_SCALE / static_cast<double>(object.size());
  return out;
}

std::vector<double> scorePoses(const DeviceField& field, const PointCloud& object, std::span<const Pose> poses,
                               const ScoreParams& params) {
  return field.gpuState() ? scorePosesGpu(field, object, poses, params) : scorePosesCpu(field, object, poses, params);
}

}  // namespace rescan::kernels
