#pragma once
// Every scene of a dataset: scenes in parallel (TBB, `jobs` at a time, stages parallel inside),
// each resumable (scene_run.h), one failing scene reported while the others finish, and a shard of the
// scene list for machines run by an outside scheduler (scene i of the list goes to shard i mod n).
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "engine/pipeline/scene_run.h"
#include "engine/store/dataset.h"

namespace rescan::pipeline {

struct BatchProgress {
  SceneProgress event;          // the stage that just started in one scene
  std::size_t steps_done = 0;   // inductive steps finished (or found finished) over the batch
  std::size_t steps_total = 0;  // inductive steps of the batch's scenes
  std::size_t scenes_done = 0, scenes_failed = 0, scenes_total = 0;
  double elapsed = 0.0;         // seconds since the batch started
  double eta = -1.0;            // seconds left, from the mean time of the steps computed so far (-1: unknown)
};

struct BatchParams {
  SceneRunParams scene;               // resume, pipeline parameters (scene.progress is ignored: use progress)
  std::vector<std::string> scenes;    // only these (empty: all of scene_list.txt)
  int jobs = 1;                       // scenes at a time (>= 1)
  int shard_index = 0;                // this machine's shard, 0-based ...
  int shard_count = 1;                // ... of this many
  // Opens the kernel device for one scene (called once per scene, so scenes never share Vulkan state);
  // empty or returning nullptr: CPU kernels.
  std::function<std::unique_ptr<gpu::Context>()> open_device;
  std::function<void(const BatchProgress&)> progress;  // serialised: never called concurrently
  // Parse each scene's equivalence files and truth.json before running it, so a scene the evaluation
  // could not score fails alone, with the reason, instead of the scoring of the whole batch.
  bool check_scoring_inputs = true;
};

struct SceneOutcome {
  std::string scene;
  bool ok = false;
  std::string error;        // one line, when !ok
  SceneRunResult result;    // when ok
  std::string device;       // "cpu" or the Vulkan device name
};

struct BatchResult {
  std::vector<SceneOutcome> scenes;  // in scene-list order (this shard's scenes)
  std::size_t failed = 0;
  double seconds = 0.0;
  std::size_t peak_rss_bytes = 0;    // maximum resident set size of the process so far
};

// The scenes of shard `index` of `count` among `selected` (in order): positions p with p % count == index.
// Throws InvalidArgument when count < 1 or index is outside [0, count).
std::vector<const store::Scene*> shardScenes(const std::vector<const store::Scene*>& selected, int index, int count);

// "i/n" with 1 <= i <= n (1-based, e.g. Slurm: $((SLURM_ARRAY_TASK_ID + 1))/N) -> (i - 1, n).
// Throws InvalidArgument naming the text for anything but two integers with 1 <= i <= n.
std::pair<int, int> parseShard(const std::string& text);

// The scenes runBatch runs with `params`: the selection (params.scenes, in the given order; else
// scene_list.txt's), then the shard of it. Throws as runBatch.
std::vector<const store::Scene*> batchScenes(const store::Dataset& dataset, const BatchParams& params);

// Runs every scene of the shard. Never throws for a scene's failure (it is recorded, as is a scene the
// dataset could not open: Scene::problem); throws InvalidArgument for bad parameters or unknown scene names.
BatchResult runBatch(const store::Dataset& dataset, const std::filesystem::path& out, const BatchParams& params);

}  // namespace rescan::pipeline
