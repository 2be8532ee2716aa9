// CPU reference of score_poses.comp (same float arithmetic, same fixed-point sum). Parallel over poses;
// each pose is summed serially in point order with integers, so results never depend on thread count.
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "kernels/propose/kernel_inputs.h"
#include "kernels/propose/score_poses.h"
#include "shaders/shared/score_poses_layout.h"

namespace rescan::kernels {
namespace {
constexpr std::size_t kChunk = 128;  // object points looked up together

bool sameRotation(const detail::PoseF& a, const detail::PoseF& b) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (a.r[i][j] != b.r[i][j]) return false;
  return true;
}
}  // namespace

std::vector<double> scorePosesCpu(const DeviceField& dfield, const PointCloud& object, std::span<const Pose> poses,
                                  const ScoreParams& params) {
  detail::checkObject("scorePoses", object, SCORE_MAX_POINTS);
  detail::checkPoses("scorePoses", poses);
  std::vector<double> out(poses.size(), 0.0);
  if (object.empty() || poses.empty()) return out;
  const NearestField& f = dfield.field();
  const float max_d2 = params.max_dist * params.max_dist;
  const float cos_max = detail::cosDegrees(params.max_normal_deg);
  const float kd = 1.0f / (2.0f * params.sigma_dist * params.sigma_dist);
  const float kt = 1.0f / (2.0f * params.sigma_normal * params.sigma_normal);
  const bool plane = params.variant == ScoreVariant::kPointToPlane;
  const std::size_t n = object.size();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, poses.size(), 16), [&](const tbb::blocked_range<std::size_t>& r) {
    std::array<Vec3f, kChunk> turned, turned_normal, posed;
    std::array<std::int32_t, kChunk> found;
    std::vector<detail::PoseF> group;
    std::vector<std::uint64_t> acc;
    for (std::size_t k = r.begin(); k != r.end();) {
      // Consecutive poses with the same rotation (the proposal grid's yaw rows) turn each point once;
      // posed = turned + t is the very arithmetic of PoseF::apply.
      group.assign(1, detail::toPoseF(poses[k]));
      while (k + group.size() != r.end()) {
        const detail::PoseF next = detail::toPoseF(poses[k + group.size()]);
        if (!sameRotation(next, group.front())) break;
        group.push_back(next);
      }
      acc.assign(group.size(), 0);
      // In chunks: all lookups of a pose first (branch-free, so their loads overlap), then its hits.
      for (std::size_t base = 0; base < n; base += kChunk) {
        const std::size_t m = std::min(kChunk, n - base);
        for (std::size_t i = 0; i < m; ++i) {
          turned[i] = group.front().rotate(object.positions[base + i]);
          turned_normal[i] = group.front().rotate(object.normals[base + i]);
        }
        for (std::size_t g = 0; g < group.size(); ++g) {
          const Vec3f t(group[g].r[0][3], group[g].r[1][3], group[g].r[2][3]);
          for (std::size_t i = 0; i < m; ++i) {
            posed[i] = turned[i] + t;
            found[i] = f.lookup(posed[i]);
          }
          for (std::size_t i = 0; i < m; ++i) {
            const std::int32_t q = found[i];
            if (q < 0) continue;
            const Vec3f& p = posed[i];
            const auto& qp = f.points[static_cast<std::size_t>(q)];
            const float dx = p.x() - qp[0], dy = p.y() - qp[1], dz = p.z() - qp[2];
            const float d2 = dx * dx + dy * dy + dz * dz;
            if (d2 > max_d2) continue;
            const auto& qn = f.normals[static_cast<std::size_t>(q)];
            const Vec3f& nn = turned_normal[i];
            float c = nn.x() * qn[0] + nn.y() * qn[1] + nn.z() * qn[2];
            if (params.unsigned_normals) c = std::abs(c);
            if (c < cos_max) continue;
            const float theta = std::acos(std::clamp(c, -1.0f, 1.0f));
            const float dd = plane ? std::abs(qn[0] * dx + qn[1] * dy + qn[2] * dz) : std::sqrt(d2);
            const float s = params.weight_normal * std::exp(-theta * theta * kt) + params.weight_dist * std::exp(-dd * dd * kd);
            acc[g] += static_cast<std::uint32_t>(std::clamp(s, 0.0f, 1.0f) * static_cast<float>(SCORE_FIXED_SCALE) + 0.5f);
          }
        }
      }
      for (std::size_t g = 0; g < group.size(); ++g)
        out[k + g] = static_cast<double>(acc[g]) / SCORE_FIXED_SCALE / static_cast<double>(n);
      k += group.size();
    }
  });
  return out;
}

}  // namespace rescan::kernels
