#pragma once
// Gravity-constrained point-to-plane ICP at many poses at once (Rescan section 3.3). Unlike the reference
// implementation, which centres source and target on their own centroids (so a translation offset is
// never corrected) and solves without a check, the linearisation is about a per-pose pivot in the scan
// frame and every solve is guarded (docs/reference.md, "ICP").
// icpSystems accumulates, per pose, rescan::IcpSystem (engine/core/icp_system.h) over the correspondences
// posed object point p -> the field's nearest scan point q (|p - q| <= max_dist, posed object normal within
// max_normal_deg of the scan normal n_q), pivot = the given per-pose point. The Vulkan kernel
// (icp_step.comp) sums in float, one invocation per pose, the CPU reference in double, both in point
// order; both are deterministic. refinePoses iterates: systems -> solveIcpStep (degenerate-system guard)
// -> new pose = delta * pose, so ICP can run at every grid location or on the survivors of a pass.
#include <span>
#include <vector>

#include "engine/core/icp_system.h"
#include "engine/core/math.h"
#include "engine/core/point_cloud.h"
#include "kernels/propose/device_field.h"

namespace rescan::kernels {

struct IcpCorrespondenceParams {
  float max_dist = 0.10f;        // metres
  float max_normal_deg = 60.0f;  // degrees
  bool unsigned_normals = true;  // compare normals up to sign (see ScoreParams::unsigned_normals)
};

// Useful arithmetic per (pose, object point) with a correspondence: transform (30), lookup (10), tests (12),
// Jacobian (5), 10 + 4 products and sums of the normal equations (~30), residual terms (6).
inline constexpr double kIcpFlopsPerPointPose = 93.0;

// One IcpSystem per pose. `object` in its own frame with unit normals (at most 2^24 points); `pivots` one
// per pose (scan frame). Throws InvalidArgument for missing normals, non-finite values, or
// poses.size() != pivots.size(); GpuError from Vulkan.
std::vector<IcpSystem> icpSystems(const DeviceField& field, const PointCloud& object, std::span<const Pose> poses,
                                  std::span<const Vec3d> pivots, const IcpCorrespondenceParams& params = {});
std::vector<IcpSystem> icpSystemsCpu(const DeviceField& field, const PointCloud& object, std::span<const Pose> poses,
                                     std::span<const Vec3d> pivots, const IcpCorrespondenceParams& params = {});
std::vector<IcpSystem> icpSystemsGpu(const DeviceField& field, const PointCloud& object, std::span<const Pose> poses,
                                     std::span<const Vec3d> pivots, const IcpCorrespondenceParams& params = {});

struct IcpRefineParams {
  int iterations = 10;                 // maximum ICP steps per pose
  IcpCorrespondenceParams correspondences;
  IcpSolveParams solve;                // rotation_scale <= 0: the object's x-z radius (min 0.1 m)
  double converged_translation = 1e-4; // metres: a step shorter than this (and below the rotation) stops
  double converged_rotation = 1e-4;    // radians
};

struct IcpRefineResult {
  std::vector<Pose> poses;          // refined, one per input pose (unchanged where no step was accepted)
  std::vector<int> steps;           // accepted steps per pose
  std::vector<double> rms;          // point-to-plane rms of the last system evaluated, metres
  std::size_t rejected = 0;         // solves that came back not ok (degenerate or too large)
  std::size_t point_evaluations = 0;  // sum over iterations of active poses x object points
};

// Refines every pose. Poses stay gravity-aligned (yaw about +Y, translation in x-z, and y when
// solve.solve_y). Deterministic. Same errors as icpSystems.
IcpRefineResult refinePoses(const DeviceField& field, const PointCloud& object, std::span<const Pose> poses,
                            const IcpRefineParams& params = {});

}  // namespace rescan::kernels
