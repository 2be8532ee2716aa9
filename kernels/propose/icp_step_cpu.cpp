// CPU reference of icp_step.comp (IcpSystem::add in double, point order), and the shared host loop
// refinePoses. Parallel over poses only: results never depend on the thread count.
#include <tbb/parallel_for.h>

#include <cmath>
#include <string>

#include "kernels/propose/icp_step.h"
#include "kernels/propose/kernel_inputs.h"
#include "shaders/shared/icp_step_layout.h"

namespace rescan::kernels {

std::vector<IcpSystem> icpSystemsCpu(const DeviceField& dfield, const PointCloud& object, std::span<const Pose> poses,
                                     std::span<const Vec3d> pivots, const IcpCorrespondenceParams& params) {
  detail::checkIcpInputs(object, poses, pivots, ICP_MAX_POINTS);
  std::vector<IcpSystem> out(poses.size());
  if (object.empty()) return out;
  const NearestField& f = dfield.field();
  const float max_d2 = params.max_dist * params.max_dist;
  const float cos_max = detail::cosDegrees(params.max_normal_deg);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, poses.size(), 4), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t k = r.begin(); k != r.end(); ++k) {
      const detail::PoseF P = detail::toPoseF(poses[k]);
      const Vec3d pivot = pivots[k].cast<float>().cast<double>();  // the GPU sees the pivot in float
      IcpSystem sys;
      for (std::size_t i = 0; i < object.size(); ++i) {
        const Vec3f p = P.apply(object.positions[i]);
        const Vec3f n0 = P.rotate(object.normals[i]);
        const std::int32_t q = f.lookup(p);
        if (q < 0) continue;
        const auto& qp = f.points[static_cast<std::size_t>(q)];
        const auto& qn = f.normals[static_cast<std::size_t>(q)];
        const float dx = p.x() - qp[0], dy = p.y() - qp[1], dz = p.z() - qp[2];
        if (dx * dx + dy * dy + dz * dz > max_d2) continue;
        float cn = n0.x() * qn[0] + n0.y() * qn[1] + n0.z() * qn[2];
        if (params.unsigned_normals) cn = std::abs(cn);
        if (cn < cos_max) continue;
        sys.add(p.cast<double>(), Vec3d(qp[0], qp[1], qp[2]), Vec3d(qn[0], qn[1], qn[2]), pivot, 1.0);
      }
      out[k] = sys;
    }
  });
  return out;
}

IcpRefineResult refinePoses(const DeviceField& field, const PointCloud& object, std::span<const Pose> poses,
                            const IcpRefineParams& params) {
  if (params.iterations < 0) throw InvalidArgument("refinePoses: iterations must be >= 0, got " + std::to_string(params.iterations));
  IcpRefineResult res;
  res.poses.assign(poses.begin(), poses.end());
  res.steps.assign(poses.size(), 0);
  res.rms.assign(poses.size(), 0.0);
  detail::checkPoses("refinePoses", poses);
  if (object.empty() || poses.empty()) return res;
  // Pivot: the object's centroid, posed. Rotation scale: its x-z radius about the centroid.
  Vec3d c = Vec3d::Zero();
  for (const Vec3f& p : object.positions) c += p.cast<double>();
  c /= static_cast<double>(object.size());
  double radius = 0.0;
  for (const Vec3f& p : object.positions) radius = std::max(radius, std::hypot(p.x() - c.x(), p.z() - c.z()));
  IcpSolveParams solve = params.solve;
  if (solve.rotation_scale <= 0.0) solve.rotation_scale = std::max(radius, 0.1);

  std::vector<std::size_t> active(poses.size());
  for (std::size_t i = 0; i < active.size(); ++i) active[i] = i;
  for (int it = 0; it < params.iterations && !active.empty(); ++it) {
    std::vector<Pose> cur(active.size());
    std::vector<Vec3d> piv(active.size());
    for (std::size_t a = 0; a < active.size(); ++a) {
      cur[a] = res.poses[active[a]];
      piv[a] = cur[a].R * c + cur[a].t;
    }
    const std::vector<IcpSystem> sys = icpSystems(field, object, cur, piv, params.correspondences);
    res.point_evaluations += active.size() * object.size();
    std::vector<std::size_t> still;
    for (std::size_t a = 0; a < active.size(); ++a) {
      const std::size_t k = active[a];
      const IcpStep step = solveIcpStep(sys[a], piv[a], solve);
      res.rms[k] = step.rms;
      if (!step.ok) {
        ++res.rejected;
        continue;
      }
      res.poses[k] = step.delta * res.poses[k];
      ++res.steps[k];
      const double dt = step.delta.t.norm();  // includes the pivot term; conservative
      const double dr = Pose().rotationAngleTo(step.delta);
      if (dt > params.converged_translation || dr > params.converged_rotation) still.push_back(k);
    }
    active.swap(still);
  }
  return res;
}

}  // namespace rescan::kernels
