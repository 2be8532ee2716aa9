// Pose scoring and ICP kernels (Rescan section 3.3): poses scored per second, Vulkan (lavapipe here)
// against the CPU reference, across object sizes and pose counts; and the NearestField build.
// Counters: poses/s, point-poses/s, GFLOP/s (useful arithmetic, kernels/propose/score_poses.h) and the fraction
// of the Vulkan device's peak, measured in the same process (bench/peak.h; on lavapipe the CPU rows compare
// with the same cores' peak). Label: the device.
#include <benchmark/benchmark.h>

#include <memory>

#include "bench/peak.h"
#include "engine/core/random.h"
#include "engine/gpu/context.h"
#include "kernels/propose/icp_step.h"
#include "kernels/propose/score_poses.h"
#include "vdb/propose/build_nearest_field.h"

namespace rescan {
namespace {

PointCloud boxSurface(const Vec3f& lo, const Vec3f& hi, float s) {
  PointCloud c;
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      const int nu = static_cast<int>((hi[u] - lo[u]) / s) + 1, nv = static_cast<int>((hi[v] - lo[v]) / s) + 1;
      for (int i = 0; i < nu; ++i)
        for (int j = 0; j < nv; ++j) {
          Vec3f p;
          p[axis] = side ? hi[axis] : lo[axis];
          p[u] = lo[u] + static_cast<float>(i) * s;
          p[v] = lo[v] + static_cast<float>(j) * s;
          Vec3f n = Vec3f::Zero();
          n[axis] = side ? 1.f : -1.f;
          c.positions.push_back(p);
          c.normals.push_back(n);
        }
    }
  return c;
}

struct Fixture {
  PointCloud scan;
  NearestField field;
  std::unique_ptr<gpu::Context> ctx;
  Fixture() {
    scan = boxSurface({-2, -0.02f, -2}, {2, 0, 2}, 0.02f);
    const PointCloud walls = boxSurface({-2.02f, 0, -2}, {-2, 2.5f, 2}, 0.02f);
    scan.positions.insert(scan.positions.end(), walls.positions.begin(), walls.positions.end());
    scan.normals.insert(scan.normals.end(), walls.normals.begin(), walls.normals.end());
    const PointCloud table = boxSurface({0.2f, 0, 0.3f}, {1.4f, 0.75f, 1.1f}, 0.015f);
    scan.positions.insert(scan.positions.end(), table.positions.begin(), table.positions.end());
    scan.normals.insert(scan.normals.end(), table.normals.begin(), table.normals.end());
    field = vdb::buildNearestField(scan);
    ctx = gpu::openContext(gpu::DeviceKind::kAuto);
  }
};
Fixture& fixture() {
  static Fixture f;
  return f;
}

PointCloud objectOfSize(std::size_t n) {
  // A box surface sampled to about n points.
  PointCloud c = boxSurface({-0.3f, 0, -0.25f}, {0.3f, 0.8f, 0.25f}, 0.01f);
  PointCloud out;
  const std::size_t stride = std::max<std::size_t>(1, c.size() / n);
  for (std::size_t i = 0; i < c.size() && out.size() < n; i += stride) {
    out.positions.push_back(c.positions[i]);
    out.normals.push_back(c.normals[i]);
  }
  return out;
}

std::vector<Pose> gridPoses(std::size_t n) {
  std::vector<Pose> poses;
  Rng rng(7);
  for (std::size_t i = 0; i < n; ++i) poses.push_back(Pose::floor(rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-3.14, 3.14)));
  return poses;
}

void scoreBench(benchmark::State& state, bool gpu_path) {
  Fixture& f = fixture();
  if (gpu_path && !f.ctx) {
    state.SkipWithError("no Vulkan device");
    return;
  }
  const PointCloud obj = objectOfSize(static_cast<std::size_t>(state.range(0)));
  const std::vector<Pose> poses = gridPoses(static_cast<std::size_t>(state.range(1)));
  const kernels::DeviceField df(gpu_path ? f.ctx.get() : nullptr, f.field);
  kernels::scorePoses(df, obj, std::span<const Pose>(poses.data(), 1));  // pipeline creation / JIT outside timing
  for (auto _ : state) benchmark::DoNotOptimize(kernels::scorePoses(df, obj, poses));
  const double pp = static_cast<double>(poses.size()) * static_cast<double>(obj.size());
  state.counters["poses_per_s"] = benchmark::Counter(static_cast<double>(poses.size()), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["point_poses_per_s"] = benchmark::Counter(pp, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["flops_per_pose"] = kernels::kScoreFlopsPerPointPose * static_cast<double>(obj.size());
  state.counters["GFLOP_per_s"] = benchmark::Counter(pp * kernels::kScoreFlopsPerPointPose * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
  if (f.ctx)
    state.counters["frac_vulkan_peak"] = benchmark::Counter(pp * kernels::kScoreFlopsPerPointPose / bench::devicePeakFlops(*f.ctx),
                                                            benchmark::Counter::kIsIterationInvariantRate);
  state.counters["points"] = static_cast<double>(obj.size());
  state.SetLabel(kernels::deviceName(gpu_path ? f.ctx.get() : nullptr) + " (Vulkan device: " +
                 (f.ctx ? f.ctx->deviceName() : std::string("none")) + ")");
}
void BM_ScoreCpu(benchmark::State& s) { scoreBench(s, false); }
void BM_ScoreVulkan(benchmark::State& s) { scoreBench(s, true); }
#define SCORE_ARGS ->ArgsProduct({{250, 1000, 4000}, {2000, 20000}})->Unit(benchmark::kMillisecond)->UseRealTime()
BENCHMARK(BM_ScoreCpu) SCORE_ARGS;
BENCHMARK(BM_ScoreVulkan) SCORE_ARGS;

void icpBench(benchmark::State& state, bool gpu_path) {
  Fixture& f = fixture();
  if (gpu_path && !f.ctx) {
    state.SkipWithError("no Vulkan device");
    return;
  }
  const PointCloud obj = objectOfSize(static_cast<std::size_t>(state.range(0)));
  const std::vector<Pose> poses = gridPoses(static_cast<std::size_t>(state.range(1)));
  std::vector<Vec3d> piv;
  for (const Pose& p : poses) piv.push_back(p.t);
  const kernels::DeviceField df(gpu_path ? f.ctx.get() : nullptr, f.field);
  kernels::icpSystems(df, obj, std::span<const Pose>(poses.data(), 1), std::span<const Vec3d>(piv.data(), 1));
  for (auto _ : state) benchmark::DoNotOptimize(kernels::icpSystems(df, obj, poses, piv));
  const double pp = static_cast<double>(poses.size()) * static_cast<double>(obj.size());
  state.counters["poses_per_s"] = benchmark::Counter(static_cast<double>(poses.size()), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["point_poses_per_s"] = benchmark::Counter(pp, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["flops_per_pose"] = kernels::kIcpFlopsPerPointPose * static_cast<double>(obj.size());
  if (f.ctx)
    state.counters["frac_vulkan_peak"] = benchmark::Counter(pp * kernels::kIcpFlopsPerPointPose / bench::devicePeakFlops(*f.ctx),
                                                            benchmark::Counter::kIsIterationInvariantRate);
  state.SetLabel(kernels::deviceName(gpu_path ? f.ctx.get() : nullptr));
}
void BM_IcpStepCpu(benchmark::State& s) { icpBench(s, false); }
void BM_IcpStepVulkan(benchmark::State& s) { icpBench(s, true); }
BENCHMARK(BM_IcpStepCpu)->ArgsProduct({{250, 1000}, {2000}})->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_IcpStepVulkan)->ArgsProduct({{250, 1000}, {2000}})->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_BuildNearestField(benchmark::State& state) {
  const Fixture& f = fixture();
  vdb::NearestFieldParams p;
  p.voxel = static_cast<float>(state.range(0)) / 1000.0f;
  vdb::NearestFieldStats st;
  for (auto _ : state) benchmark::DoNotOptimize(vdb::buildNearestField(f.scan, p, &st));
  state.counters["scan_points"] = static_cast<double>(f.scan.size());
  state.counters["active_voxels"] = static_cast<double>(st.active_voxels);
  state.counters["leaves"] = static_cast<double>(st.leaves);
}
BENCHMARK(BM_BuildNearestField)->Arg(20)->Arg(40)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace rescan
