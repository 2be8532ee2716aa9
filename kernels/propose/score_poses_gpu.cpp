// Host wrapper of score_poses.comp: uploads the object and the poses, one invocation per pose, reads back
// the per-pose fixed-point sums.
#include <cmath>
#include <numbers>

#include "kernels/propose/device_field_gpu.h"
#include "kernels/propose/kernel_inputs.h"
#include "kernels/propose/score_poses.h"
#include "shaders/score_poses.comp.spv.h"
#include "shaders/shared/score_poses_layout.h"

namespace rescan::kernels {

std::vector<double> scorePosesGpu(const DeviceField& dfield, const PointCloud& object, std::span<const Pose> poses,
                                  const ScoreParams& params) {
  DeviceFieldGpu* g = dfield.gpuState();
  if (!g) throw InvalidArgument("scorePosesGpu: the field was not uploaded to a Vulkan context");
  detail::checkObject("scorePoses", object, SCORE_MAX_POINTS);
  detail::checkPoses("scorePoses", poses);
  std::vector<double> out(poses.size(), 0.0);
  if (object.empty() || poses.empty()) return out;
  gpu::Context& ctx = *g->ctx;

  const std::vector<shaders::PointNormal> pts = detail::toPointNormals(object);
  std::vector<shaders::PoseRows> rows(poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) rows[i] = detail::toPoseRows(poses[i]);

  shaders::ScorePush push{};
  push.field = g->header;
  push.params0 = {params.max_dist, std::cos(params.max_normal_deg * std::numbers::pi_v<float> / 180.0f),
                  1.0f / (2.0f * params.sigma_dist * params.sigma_dist),
                  1.0f / (2.0f * params.sigma_normal * params.sigma_normal)};
  push.params1 = {params.weight_normal, params.weight_dist, params.variant == ScoreVariant::kPointToPlane ? 1.0f : 0.0f,
                  params.unsigned_normals ? 1.0f : 0.0f};
  push.pose_count = static_cast<std::uint32_t>(poses.size());
  push.point_count = static_cast<std::uint32_t>(object.size());
  std::uint32_t gx = 1, gy = 1;
  detail::dispatchShape(gpu::groupsFor(poses.size(), SCORE_WORKGROUP), gx, gy);
  push.groups_x = gx;
  std::vector<std::uint32_t> sums;
  {
    std::lock_guard<std::mutex> lock(g->mutex);
    auto& io = g->score_io;
    bool grown = ensureCapacity(ctx, io.object, pts.size() * sizeof(pts[0]));
    grown = ensureCapacity(ctx, io.poses, rows.size() * sizeof(rows[0])) || grown;
    grown = ensureCapacity(ctx, io.result, poses.size() * sizeof(std::uint32_t)) || grown;
    if (grown) g->score.reset();
    io.object.upload(pts.data(), pts.size() * sizeof(pts[0]));
    io.poses.upload(rows.data(), rows.size() * sizeof(rows[0]));
    if (!g->score)
      g->score = std::make_unique<gpu::ComputePipeline>(ctx, std::span<const std::uint32_t>(kScorePosesCompSpv), 6,
                                                        static_cast<std::uint32_t>(sizeof(push)), "score_poses");
    const gpu::Buffer* bufs[6] = {&g->block_table, &g->leaf_voxels, &g->scan, &io.object, &io.poses, &io.result};
    g->score->run(bufs, &push, gx, gy);
    sums = io.result.download<std::uint32_t>(poses.size());
  }
  for (std::size_t i = 0; i < poses.size(); ++i)
    out[i] = static_cast<double>(sums[i]) / SCORE_FIXED_SCALE / static_cast<double>(object.size());
  return out;
}

std::vector<double> scorePoses(const DeviceField& field, const PointCloud& object, std::span<const Pose> poses,
                               const ScoreParams& params) {
  return field.gpuState() ? scorePosesGpu(field, object, poses, params) : scorePosesCpu(field, object, poses, params);
}

}  // namespace rescan::kernels
