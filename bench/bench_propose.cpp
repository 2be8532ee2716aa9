// The whole pose-proposal stage (Rescan section 3.3) per scan on `rescan synth` presets, Vulkan (lavapipe
// here) against the CPU reference, with ICP on the survivors (default) or at every grid pose
// (icp_everywhere). Counters: seconds per scan, poses scored, point-poses/s, the fraction of the Vulkan
// device's measured peak (bench/peak.h; counted with kernels::kScoreFlopsPerPointPose), and proposal recall
// (an object present in the scan has a candidate within 0.2 m: the paper's figure 3 protocol) and
// precision (its best candidate is within 0.2 m). Datasets are generated once under $TMPDIR.
// The label names the device. Args: preset (0 tiny, 1 paper with one scene, 2 the whole paper preset:
// 13 scenes, 32 scans, 3 cluttered with one scene: 4 steps, about 80 k points and 40 dynamic objects per
// scan), device (0 cpu, 1 vulkan), icp_everywhere (0/1). BM_NearestField times the scan's field alone
// (vdb/propose/build_nearest_field.h) on the same scans.
#include <benchmark/benchmark.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>

#include "bench/device.h"
#include "bench/peak.h"
#include "engine/core/fs.h"
#include "engine/gpu/context.h"
#include "engine/io/ply.h"
#include "engine/propose/propose.h"
#include "engine/store/init_model.h"
#include "engine/synth/dataset_writer.h"
#include "vdb/propose/build_nearest_field.h"

namespace rescan {
namespace {

struct SceneData {
  std::vector<PointCloud> scans;  // steps 0..K-1
  TemporalModel model;            // from step 0
  nlohmann::json truth;
};
using Data = std::vector<SceneData>;

const Data& dataset(int preset) {
  static std::map<int, Data> cache;
  auto it = cache.find(preset);
  if (it != cache.end()) return it->second;
  synth::DatasetParams p;
  p.preset = preset == 0 ? synth::Preset::kTiny : preset == 3 ? synth::Preset::kCluttered : synth::Preset::kPaper;
  p.scenes = preset == 2 ? 0 : 1;  // 0: the preset's count
  p.seed = 1;
  p.out = std::filesystem::temp_directory_path() /
          (std::string("rescan_bench_propose_") + synth::presetName(p.preset) + (preset == 2 ? "_all" : ""));
  if (!std::filesystem::exists(p.out / "scene_list.txt")) synth::writeDataset(p);
  const int scenes = p.scenes > 0 ? p.scenes : synth::presetSceneCount(p.preset);
  Data data;
  for (int s = 0; s < scenes; ++s) {
    const std::string scene = synth::sceneName(p.preset, s);
    SceneData d;
    for (int k = 0; k < synth::presetSteps(p.preset, s); ++k)
      d.scans.push_back(
          io::readPointCloud((p.out / scene / "gt_segmentation" / (scene + "_" + std::to_string(k) + ".ply")).string()));
    d.model = store::initModel(d.scans[0], "step0").model;
    d.truth = nlohmann::json::parse(fs::readFile(p.out / scene / "truth.json"));
    data.push_back(std::move(d));
  }
  return cache.emplace(preset, std::move(data)).first->second;
}

std::optional<Pose> truthPose(const nlohmann::json& truth, int k, std::int32_t inst) {
  for (const auto& o : truth["steps"][static_cast<std::size_t>(k)]["objects"])
    if (o["instance"].get<std::int32_t>() == inst) {
      Mat4d m;
      for (int i = 0; i < 16; ++i) m(i / 4, i % 4) = o["pose"][static_cast<std::size_t>(i)].get<double>();
      return Pose::fromMatrix(m, 1e-4);
    }
  return std::nullopt;
}

void BM_ProposeStage(benchmark::State& state) {
  const Data& data = dataset(static_cast<int>(state.range(0)));
  std::unique_ptr<gpu::Context> ctx;
  if (!bench::openDevice(state, state.range(1) == 1, ctx)) return;
  propose::ProposeParams params;
  params.icp_everywhere = state.range(2) == 1;
  std::size_t scans = 0, scored = 0, evals = 0, present = 0, recalled = 0, top = 0, candidates = 0;
  double seconds = 0.0;
  std::size_t max_points = 0;
  for (auto _ : state) {
    for (const SceneData& d : data) {
      for (std::size_t k = 1; k < d.scans.size(); ++k) {
        max_points = std::max(max_points, d.scans[k].size());
        const propose::ProposeResult r = propose::proposePoses(d.model, d.scans[k], ctx.get(), params);
        ++scans;
        seconds += r.seconds;
        scored += r.poses_scored;
        evals += r.point_pose_evaluations;
        for (const ObjectModel& obj : d.model.objects) {
          if (d.model.isStatic(obj)) continue;
          const auto p0 = truthPose(d.truth, 0, obj.uid);
          const auto pk = truthPose(d.truth, static_cast<int>(k), obj.uid);
          const ObjectProposals* props = r.proposals.find(obj.uid);
          if (!p0 || !pk || !props) continue;
          Vec3d c = Vec3d::Zero();
          for (const Vec3f& p : obj.geometry.positions) c += p.cast<double>();
          c /= static_cast<double>(std::max<std::size_t>(1, obj.geometry.size()));
          const Pose tk = *pk * p0->inverse() * d.model.arrangements[0].find(obj.uid)->pose;
          const Vec3d want = tk.R * c + tk.t;
          ++present;
          candidates += props->candidates.size();
          bool any = false;
          for (std::size_t i = 0; i < props->candidates.size(); ++i) {
            const Vec3d q = props->candidates[i].pose.R * c + props->candidates[i].pose.t;
            const bool hit = std::hypot(q.x() - want.x(), q.z() - want.z()) < 0.2;
            any = any || hit;
            if (i == 0 && hit) ++top;
          }
          recalled += any ? 1 : 0;
        }
      }
    }
  }
  const double n = static_cast<double>(scans);
  state.counters["seconds_per_scan"] = seconds / n;
  state.counters["poses_scored_per_scan"] = static_cast<double>(scored) / n;
  state.counters["point_poses_per_s"] = static_cast<double>(evals) / seconds;
  if (ctx)
    state.counters["frac_vulkan_peak"] = static_cast<double>(evals) * kernels::kScoreFlopsPerPointPose / seconds / bench::devicePeakFlops(*ctx);
  state.counters["recall"] = present ? static_cast<double>(recalled) / static_cast<double>(present) : 0.0;
  state.counters["precision_top1"] = present ? static_cast<double>(top) / static_cast<double>(present) : 0.0;
  state.counters["candidates_per_object"] = present ? static_cast<double>(candidates) / static_cast<double>(present) : 0.0;
  state.counters["scans"] = n;
  state.counters["max_scan_points"] = static_cast<double>(max_points);
  state.SetLabel(std::string(kernels::deviceName(ctx.get())) + (params.icp_everywhere ? ", icp everywhere" : ", icp on survivors"));
}
BENCHMARK(BM_ProposeStage)
    ->ArgsProduct({{0}, {0, 1}, {0, 1}})
    ->Args({1, 1, 0})
    ->Args({1, 0, 0})
    ->Args({2, 0, 0})
    ->Args({2, 1, 0})
    ->Args({3, 0, 0})
    ->Args({3, 1, 0})
    ->Iterations(1)
    ->Unit(benchmark::kSecond)
    ->UseRealTime();

// The scan's NearestField (the synthetic scans carry normals): seconds
// per scan, active voxels and leaves. Args: preset as above, voxel in mm (20: the proposals' field, 40:
// registration's).
void BM_NearestField(benchmark::State& state) {
  const Data& data = dataset(static_cast<int>(state.range(0)));
  std::vector<const PointCloud*> scans;
  for (const SceneData& d : data)
    for (std::size_t k = 1; k < d.scans.size(); ++k) scans.push_back(&d.scans[k]);
  std::size_t voxels = 0, leaves = 0, points = 0;
  for (auto _ : state)
    for (const PointCloud* s : scans) {
      vdb::NearestFieldStats st;
      benchmark::DoNotOptimize(vdb::buildNearestField(*s, {.voxel = static_cast<float>(state.range(1)) * 1e-3f}, &st));
      voxels = st.active_voxels;
      leaves = st.leaves;
      points = s->size();
    }
  state.counters["seconds_per_scan"] =
      benchmark::Counter(static_cast<double>(scans.size()), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["active_voxels"] = static_cast<double>(voxels);
  state.counters["leaves"] = static_cast<double>(leaves);
  state.counters["scan_points"] = static_cast<double>(points);
}
BENCHMARK(BM_NearestField)->ArgsProduct({{1, 3}, {20, 40}})->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace rescan
