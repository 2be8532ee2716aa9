#pragma once
// The batch report: report.md for people, report.json for tools. The three metrics of the paper
// in both class variants per scene and overall, the no-motion baseline beside them, the paper's published
// numbers for reference, time per stage and per step, peak memory, failures and links to the pictures.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "engine/core/class_table.h"
#include "engine/eval/metrics.h"
#include "engine/pipeline/batch.h"

namespace rescan::pipeline {

// What a shard's report (BatchParams::shard_count > 1: report.shard-<i>-of-<n>.json, shards.h) records
// beside the batch's, so that `rescan report` can check the shards are one batch and merge them.
struct ReportShard {
  int index = 0, count = 1;         // this shard, 0-based, of `count` (as BatchParams)
  std::string dataset_root;         // the dataset's absolute path
  std::string options;              // the pipeline options (SceneRunParams::options)
  std::vector<std::string> scenes;  // the whole batch's scenes (every shard's), in order (batchScenes before the shard)
  bool scored = true;               // evaluated (not --no-eval) ...
  bool baseline = true;             // ... beside the no-motion baseline in <out>/baseline
};

struct ReportInput {
  std::string dataset;                         // dataset root as given
  std::string command;                         // the command line that produced the batch
  std::string machine;                         // e.g. "2 cores, AMD EPYC 7B13" (informational)
  const BatchResult* batch = nullptr;
  std::optional<eval::EvalReport> ours;        // absent when the dataset has no later steps to score
  std::optional<eval::EvalReport> baseline;    // the no-motion baseline on the same scenes
  // Per scene (same order as batch->scenes): picture paths relative to the report's folder (may be empty).
  std::vector<std::vector<std::string>> pictures;
  std::string by_step_plot;  // the writeByStepPlot picture relative to the report's folder (empty: none)
  std::string stage_plot;    // the writeStageTimesPlot picture relative to the report's folder (empty: none)
  std::optional<ReportShard> shard;  // a shard's report: recorded as "shard" in the JSON
  ClassTable classes = ClassTable::nyu40();  // names of the classes in the change lists
  int merged_shards = 0;             // > 0: the report merges this many shards' (shards.h)
};

// The paper's numbers on its own 13-scene dataset (docs/reference.md, "The paper's numbers"): Semantic
// Label, Semantic Instance AP50, Instance Transfer.
struct PaperNumbers {
  const char* method;
  double semantic_label, ap50, instance_transfer;
};
std::vector<PaperNumbers> paperNumbers();

// Mean seconds per stage over every computed step of the batch (resumed steps included from their records),
// in pipeline order.
std::vector<StageTime> meanStageTimes(const BatchResult& batch);

// The metrics of a batch's finished scenes (predictions under `out`), and with a non-empty `baseline_dir`
// the no-motion baseline written there (kCompute; kRead: already written there, by the shards of a merged
// batch) and scored on the same scenes. Both absent when no finished scene has a later step. `last_step`
// >= 0 scores only steps 1..last_step (a batch run with until_step); `frame`: the scans' up axis and unit
// (SceneRunParams::frame), for computing the baseline. Every scene is pooled with every other
// (eval::evaluateDataset), so one call over a merged batch scores it exactly as one unsharded batch. Throws
// as eval::evaluateDataset.
struct BatchScores {
  std::optional<eval::EvalReport> ours, baseline;
};
enum class BaselinePredictions { kCompute, kRead };
BatchScores scoreBatch(const std::filesystem::path& dataset, const std::filesystem::path& out, const BatchResult& batch,
                       const std::filesystem::path& baseline_dir, int last_step = -1,
                       const io::ScanFrame& frame = {},
                       BaselinePredictions baseline_predictions = BaselinePredictions::kCompute);

std::string reportMarkdown(const ReportInput& input);
std::string reportJson(const ReportInput& input);

// Each metric by step index k (pooled over scenes), the engine beside the no-motion baseline, as a PNG:
// Semantic Label and AP50 (nyu40), Instance Transfer, moved-object IT (all, and objects under 300 points),
// unlabelled and wrong-instance rates, change-report precision and recall. Returns false (and writes
// nothing) when `input.ours` has no step to plot. Throws IoError naming the path when it cannot be written.
bool writeByStepPlot(const ReportInput& input, const std::filesystem::path& png);

// Seconds per stage by step k: a panel per stage (pipeline order) and one for the whole step, each with
// the mean over the batch's finished scenes at that k and the slowest scene's, written as a PNG. False
// (nothing written) when no finished scene has a timed step. Throws IoError when the PNG cannot be written.
bool writeStageTimesPlot(const ReportInput& input, const std::filesystem::path& png);

}  // namespace rescan::pipeline
