// Arrangement optimisation (engine/arrange) on a paper-sized problem: a paper-preset synthetic room scanned
// at steps 0 and 1 (engine/synth, 1 cm), the model from step 0 (store::initModel), the static structure of
// step 1 by RANSAC, and ~32 candidate poses per dynamic object: its true step-1 pose (when present), its
// step-0 pose (history), the true poses of same-class objects, and random floor poses, each scored by a
// simplified proposal score (0.95 exp(-d^2 / 2 (0.1)^2) of the nearest scan point within 0.1 m, mean over at
// most 400 object points; normals ignored). Counters: objects, candidates, dynamic voxels, placed objects,
// correct (objects placed within 10 cm of the truth or rightly absent), annealing iterations per second and
// the seconds of each phase.
//   BM_StaticStructure: detectStaticStructure on the step-1 scan.
//   BM_Arrange/<chains>/<variant: 0 paper weights, 1 reference annealing weights, 2 Mahalanobis intersection>:
//   optimizeArrangement, 25k iterations per chain. correct_class counts identical objects as interchangeable.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <map>

#include "engine/arrange/arrangement.h"
#include "engine/arrange/static_structure.h"
#include "engine/core/random.h"
#include "engine/points/grid_index.h"
#include "engine/store/init_model.h"
#include "engine/synth/dataset_writer.h"

namespace {

using namespace rescan;

struct PaperProblem {
  PointCloud scan;
  std::vector<std::uint8_t> mask;
  TemporalModel model;
  Arrangement previous;
  ProposalSet proposals;
  std::map<std::int32_t, Pose> truth;  // step-1 pose in the model's object frame, per present dynamic uid
};

double score(const points::GridIndex& index, const PointCloud& geometry, const Pose& pose) {
  if (geometry.empty()) return 0.0;
  const std::size_t n = std::min<std::size_t>(geometry.size(), 400);
  double sum = 0.0;
  points::Neighbor nb;
  for (std::size_t k = 0; k < n; ++k) {
    const Vec3f p = pose.apply(geometry.positions[k * geometry.size() / n]);
    if (index.nearest(p, 0.1f, nb)) sum += 0.95 * std::exp(-static_cast<double>(nb.dist2) / (2 * 0.01));
  }
  return sum / static_cast<double>(n);
}

const PaperProblem& paperProblem() {
  static const PaperProblem pp = [] {
    PaperProblem p;
    const auto scene = synth::generateScene(synth::presetSceneParams(synth::Preset::kPaper, 2), 7, "bench");
    const auto sp = synth::presetScanParams(synth::Preset::kPaper);
    const PointCloud s0 = synth::scanScene(scene, 0, sp, 7).cloud;
    p.scan = synth::scanScene(scene, 1, sp, 7).cloud;
    p.model = store::initModel(s0, "step0").model;
    p.previous = p.model.arrangements.at(0);
    p.mask = arrange::dynamicMask(arrange::detectStaticStructure(p.scan));
    const points::GridIndex index(p.scan.positions, 0.1f);
    Rng rng(3);
    const Aabb box = bounds(p.scan);
    for (const ObjectModel& o : p.model.objects) {
      if (p.model.isStatic(o)) continue;
      const Placement* p0 = p.previous.find(o.uid);
      const synth::ObjectState* t0 = scene.steps[0].find(o.uid);
      const synth::ObjectState* t1 = scene.steps[1].find(o.uid);
      if (!p0 || !t0) continue;
      if (t1) p.truth[o.uid] = t1->pose * t0->pose.inverse() * p0->pose;
    }
    for (const ObjectModel& o : p.model.objects) {
      if (p.model.isStatic(o) || !p.previous.find(o.uid)) continue;
      ObjectProposals op{o.uid, o.class_id, {}};
      const Pose p0 = p.previous.find(o.uid)->pose;
      std::vector<Pose> poses = {p0};
      for (const ObjectModel& q : p.model.objects)
        if (q.class_id == o.class_id && p.truth.count(q.uid)) {
          // Same-class objects' true places, with this object's own height and turned like the other.
          const Pose& t = p.truth[q.uid];
          poses.push_back(Pose::floor(t.t.x(), t.t.z(), t.yaw(), p0.t.y()));
        }
      while (poses.size() < 32)
        poses.push_back(Pose::floor(rng.uniform(box.min.x(), box.max.x()), rng.uniform(box.min.z(), box.max.z()),
                                    rng.uniform(-3.14159, 3.14159), p0.t.y()));
      for (std::size_t k = 0; k < poses.size(); ++k) op.candidates.push_back({poses[k], score(index, o.geometry, poses[k]), k == 0});
      std::stable_sort(op.candidates.begin(), op.candidates.end(),
                       [](const PoseCandidate& a, const PoseCandidate& b) { return a.score > b.score; });
      p.proposals.objects.push_back(std::move(op));
    }
    return p;
  }();
  return pp;
}

void BM_StaticStructure(benchmark::State& state) {
  const PaperProblem& p = paperProblem();
  std::size_t n_static = 0;
  for (auto _ : state) {
    const auto s = arrange::detectStaticStructure(p.scan);
    n_static = s.static_points;
    benchmark::DoNotOptimize(s.is_static.data());
  }
  state.counters["points"] = static_cast<double>(p.scan.size());
  state.counters["static"] = static_cast<double>(n_static);
}

void BM_Arrange(benchmark::State& state) {
  const PaperProblem& p = paperProblem();
  arrange::ArrangeParams params;
  params.chains = static_cast<int>(state.range(0));
  if (state.range(1) == 1) params.weights = arrange::Weights::referenceAnnealing();
  if (state.range(1) == 2) params.intersection.variant = arrange::IntersectionVariant::kMahalanobis;
  arrange::ArrangeInput in;
  in.scan = &p.scan;
  in.dynamic_mask = p.mask;
  in.model = &p.model;
  in.proposals = &p.proposals;
  in.previous = &p.previous;
  in.step = 1;
  arrange::ArrangeResult r;
  for (auto _ : state) {
    r = arrange::optimizeArrangement(in, params);
    benchmark::DoNotOptimize(r.arrangement.placements.data());
  }
  int correct = 0;
  for (const auto& op : p.proposals.objects) {
    const Placement* got = r.arrangement.find(op.uid);
    const auto t = p.truth.find(op.uid);
    if (t == p.truth.end())
      correct += got == nullptr;
    else
      correct += got && got->pose.floorDistanceTo(t->second) < 0.1;
  }
  // Up to interchangeable objects: placed within 10 cm of the truth of some object of its class.
  int correct_class = 0;
  for (const auto& op : p.proposals.objects) {
    const Placement* got = r.arrangement.find(op.uid);
    if (!got) {
      correct_class += p.truth.count(op.uid) == 0;
      continue;
    }
    bool ok = false;
    for (const auto& [uid, pose] : p.truth)
      if (p.model.find(uid)->class_id == op.class_id && got->pose.floorDistanceTo(pose) < 0.1) ok = true;
    correct_class += ok;
  }
  state.counters["correct_class"] = correct_class;
  int placed = 0;
  for (const auto& pl : r.arrangement.placements) placed += p.model.isStatic(*p.model.find(pl.uid)) ? 0 : 1;
  state.counters["objects"] = static_cast<double>(p.proposals.objects.size());
  state.counters["candidates"] = static_cast<double>(r.candidates);
  state.counters["voxels"] = static_cast<double>(r.dynamic_voxels);
  state.counters["placed"] = placed;
  state.counters["correct"] = correct;
  state.counters["objective"] = r.objective;
  state.counters["coverage"] = r.terms.coverage;
  state.counters["geometry"] = r.terms.geometry;
  state.counters["intersection"] = r.terms.intersection;
  state.counters["hysteresis"] = r.terms.hysteresis;
  if (std::getenv("RESCAN_BENCH_VERBOSE")) {
    for (const auto& op : p.proposals.objects) {
      const Placement* got = r.arrangement.find(op.uid);
      const auto t = p.truth.find(op.uid);
      std::fprintf(stderr, "uid %d class %d: truth %s", op.uid, op.class_id, t == p.truth.end() ? "absent" : "present");
      if (t != p.truth.end()) {
        const Pose& p0 = p.previous.find(op.uid)->pose;
        std::fprintf(stderr, " moved %.2f m", t->second.floorDistanceTo(p0));
        int rank = -1;
        for (std::size_t k = 0; k < op.candidates.size(); ++k)
          if (op.candidates[k].pose.floorDistanceTo(t->second) < 0.1 && rank < 0) rank = static_cast<int>(k);
        std::fprintf(stderr, " truth rank %d score %.3f best %.3f", rank, rank >= 0 ? op.candidates[static_cast<std::size_t>(rank)].score : -1.0,
                     op.candidates.empty() ? -1.0 : op.candidates[0].score);
      }
      if (got)
        std::fprintf(stderr, " -> placed score %.3f dist-to-truth %.2f\n", got->score,
                     t == p.truth.end() ? -1.0 : got->pose.floorDistanceTo(t->second));
      else
        std::fprintf(stderr, " -> absent\n");
    }
    std::fprintf(stderr, "objective %.4f terms %.3f %.3f %.3f %.3f\n", r.objective, r.terms.coverage, r.terms.geometry,
                 r.terms.intersection, r.terms.hysteresis);
  }
  state.counters["s_setup"] = r.seconds_setup;
  state.counters["s_greedy"] = r.seconds_greedy;
  state.counters["s_anneal"] = r.seconds_anneal;
  state.counters["iter_per_s"] = r.seconds_anneal > 0 ? r.iterations / r.seconds_anneal : 0.0;
}

BENCHMARK(BM_StaticStructure)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_Arrange)->Args({1, 0})->Args({2, 0})->Args({1, 1})->Args({1, 2})->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
