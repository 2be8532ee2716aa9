// runBatch (see batch.h): worker loops pull the next scene from a shared counter, so at most `jobs` scenes
// run at once while each scene's stages use TBB inside; progress events are serialised by one mutex.
#include "engine/pipeline/batch.h"

#include <sys/resource.h>
#include <tbb/task_group.h>

#include <atomic>
#include <chrono>
#include <mutex>

#include "engine/core/error.h"
#include "engine/eval/changes.h"
#include "engine/eval/evaluate.h"
#include "engine/gpu/context.h"

namespace rescan::pipeline {

std::vector<const store::Scene*> shardScenes(const std::vector<const store::Scene*>& selected, int index, int count) {
  if (count < 1 || index < 0 || index >= count)
    throw InvalidArgument("pipeline::shardScenes: shard " + std::to_string(index) + " of " + std::to_string(count) +
                          " does not exist");
  std::vector<const store::Scene*> out;
  for (std::size_t p = 0; p < selected.size(); ++p)
    if (static_cast<int>(p % static_cast<std::size_t>(count)) == index) out.push_back(selected[p]);
  return out;
}

std::pair<int, int> parseShard(const std::string& text) {
  const auto slash = text.find('/');
  auto bad = [&] { return InvalidArgument("--shard must be i/n with 1 <= i <= n (e.g. 2/8), got '" + text + "'"); };
  if (slash == std::string::npos) throw bad();
  try {
    std::size_t a = 0, b = 0;
    const std::string si = text.substr(0, slash), sn = text.substr(slash + 1);
    const int i = std::stoi(si, &a), n = std::stoi(sn, &b);
    if (a != si.size() || b != sn.size() || n < 1 || i < 1 || i > n) throw bad();
    return {i - 1, n};
  } catch (const std::logic_error&) {
    throw bad();
  }
}

std::vector<const store::Scene*> batchScenes(const store::Dataset& dataset, const BatchParams& params) {
  return shardScenes(eval::selectScenes(dataset, params.scenes, /*require_usable=*/false), params.shard_index,
                     params.shard_count);
}

namespace {
// What the evaluation will read besides the predictions: equivalence files and truth.json. Throws their
// IoError.
void checkScoringInputs(const store::Scene& scene) {
  for (const auto& step : scene.steps)
    if (step.equivalences) (void)store::loadEquivalences(*step.equivalences);
  if (scene.truth) {
    (void)eval::loadChangedSince0(*scene.truth);
    (void)eval::loadTruthChanges(*scene.truth);
  }
}

std::size_t peakRss() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<std::size_t>(u.ru_maxrss) * 1024;  // Linux: kilobytes
}
}  // namespace

BatchResult runBatch(const store::Dataset& dataset, const std::filesystem::path& out, const BatchParams& params) {
  if (params.jobs < 1) throw InvalidArgument("pipeline::runBatch: jobs must be >= 1, got " + std::to_string(params.jobs));
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<const store::Scene*> scenes = batchScenes(dataset, params);
  BatchResult result;
  result.scenes.resize(scenes.size());

  std::mutex mutex;  // guards the counters below and serialises progress callbacks
  BatchProgress state;
  state.scenes_total = scenes.size();
  for (const auto* s : scenes) state.steps_total += s->steps.size() > 0 ? s->steps.size() - 1 : 0;
  std::size_t computed_steps = 0;
  double computed_seconds = 0.0;
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  auto emit = [&](const SceneProgress& e) {
    if (!params.progress) return;
    state.event = e;
    state.elapsed = elapsed();
    const std::size_t left = state.steps_total - std::min(state.steps_total, state.steps_done);
    state.eta = computed_steps > 0 ? computed_seconds / static_cast<double>(computed_steps) * static_cast<double>(left) /
                                         static_cast<double>(std::max(1, params.jobs))
                                   : -1.0;
    params.progress(state);
  };

  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    for (;;) {
      const std::size_t i = next.fetch_add(1);
      if (i >= scenes.size()) return;
      const store::Scene& scene = *scenes[i];
      SceneOutcome& outcome = result.scenes[i];
      outcome.scene = scene.name;
      SceneRunParams sp = params.scene;
      int current_k = -1;  // the step of this scene being computed (-1: none)
      auto step_start = std::chrono::steady_clock::now();
      sp.progress = [&](const SceneProgress& e) {
        std::lock_guard<std::mutex> lock(mutex);
        const auto now = std::chrono::steady_clock::now();
        auto finish = [&] {  // "propose" starts every step, so it also ends the one before
          if (current_k >= 1) {
            ++state.steps_done;
            ++computed_steps;
            computed_seconds += std::chrono::duration<double>(now - step_start).count();
          }
          current_k = -1;
        };
        if (e.stage == "resumed") {
          state.steps_done += static_cast<std::size_t>(e.k);
        } else if (e.stage == "propose") {
          finish();
          current_k = e.k;
          step_start = now;
        } else if (e.stage == "done") {
          finish();
        }
        emit(e);
      };
      try {
        if (!scene.problem.empty()) throw IoError(scene.problem);
        if (params.check_scoring_inputs) checkScoringInputs(scene);
        std::unique_ptr<gpu::Context> ctx = params.open_device ? params.open_device() : nullptr;
        outcome.device = ctx ? ctx->deviceName() : "cpu";
        outcome.result = runScene(scene, dataset.classes, out, ctx.get(), sp);
        outcome.ok = true;
      } catch (const std::exception& e) {
        outcome.ok = false;
        outcome.error = e.what();
      }
      std::lock_guard<std::mutex> lock(mutex);
      ++state.scenes_done;
      if (!outcome.ok) ++state.scenes_failed;
      emit({scene.name, 0, static_cast<int>(scene.steps.size()) - 1, outcome.ok ? "finished" : "failed: " + outcome.error});
    }
  };
  const int workers = std::min<int>(params.jobs, static_cast<int>(std::max<std::size_t>(1, scenes.size())));
  tbb::task_group group;
  for (int w = 1; w < workers; ++w) group.run(worker);
  worker();
  group.wait();

  for (const auto& s : result.scenes) result.failed += s.ok ? 0 : 1;
  result.seconds = elapsed();
  result.peak_rss_bytes = peakRss();
  return result;
}

}  // namespace rescan::pipeline
