#pragma once
// Pose scoring (Rescan section 3.3; the defaults are the reference implementation's): how well an object, placed at each of many poses,
// explains the scan. For each pose, the mean over object points of
//   weight_normal * exp(-theta^2 / (2 sigma_normal^2)) + weight_dist * exp(-d^2 / (2 sigma_dist^2))
// using the field's nearest scan point q to the posed point p when |p - q| <= max_dist and the angle
// theta between posed object normal and scan normal (up to sign by default) is within max_normal_deg; 0 for the point otherwise.
// d = |p - q| (kPointDistance) or |n_q . (p - q)| (kPointToPlane). Scores are in [0, 1].
// Two implementations with one signature: CPU reference and Vulkan (score_poses.comp); scorePoses picks
// by field.context(). Per-point contributions are summed in fixed point (1/65536 units, integer), so a
// sum never depends on the order of additions or the thread count; CPU and GPU differ only where float
// rounding moves a point across a voxel or threshold boundary (tests/kernels/test_score_poses.cpp).
#include <span>
#include <vector>

#include "engine/core/math.h"
#include "engine/core/point_cloud.h"
#include "kernels/propose/device_field.h"

namespace rescan::kernels {

enum class ScoreVariant { kPointDistance, kPointToPlane };

struct ScoreParams {
  float max_dist = 0.10f;         // metres: correspondence cut-off
  float max_normal_deg = 35.0f;   // degrees: normal cone
  float sigma_dist = 0.10f;       // metres
  float sigma_normal = 0.5f;      // radians
  float weight_normal = 0.05f;    // weight of the normal term
  float weight_dist = 0.95f;      // weight of the distance term
  ScoreVariant variant = ScoreVariant::kPointDistance;
  // Compare normals up to sign (theta = angle between the lines). Scan normals are PCA normals oriented
  // by a heuristic (up, or towards the room's vertical axis), so an object face can flip sign when the
  // object moves across the room; signed comparison would then reject the whole face.
  bool unsigned_normals = true;
};

// Useful arithmetic per (pose, object point), counted for the benchmarks' achieved-FLOP/s counters:
// transform position and normal (30), lookup (10), distance (8), normal dot and clamp (6), acos (~15),
// two exponentials with their arguments (~30), weighting and fixed-point conversion (6).
inline constexpr double kScoreFlopsPerPointPose = 105.0;

// Scores of `object` (object frame: positions and unit normals, at most 65535 points) at `poses`
// (object -> scan frame), one per pose in order. An empty object scores 0. Throws InvalidArgument for
// missing normals, a non-finite point, normal or pose, or too many points; GpuError from Vulkan.
std::vector<double> scorePoses(const DeviceField& field, const PointCloud& object, std::span<const Pose> poses,
                               const ScoreParams& params = {});
std::vector<double> scorePosesCpu(const DeviceField& field, const PointCloud& object, std::span<const Pose> poses,
                                  const ScoreParams& params = {});
std::vector<double> scorePosesGpu(const DeviceField& field, const PointCloud& object, std::span<const Pose> poses,
                                  const ScoreParams& params = {});

}  // namespace rescan::kernels
