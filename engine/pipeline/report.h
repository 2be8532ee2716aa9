#pragma once
// The batch report: report.md for people, report.json for tools. The three metrics of the paper
// in both class variants per scene and overall, the no-motion baseline beside them, the paper's published
// numbers for reference, time per stage and per step, peak memory, failures and links to the pictures.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "engine/eval/metrics.h"
#include "engine/pipeline/batch.h"

namespace rescan::pipeline {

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
// the no-motion baseline written there and scored on the same scenes. Both absent when no finished scene
// has a later step. `last_step` >= 0 scores only steps 1..last_step (a batch run with until_step); `frame`:
// the scans' up axis and unit (SceneRunParams::frame), for the baseline. Throws as eval::evaluateDataset.
struct BatchScores {
  std::optional<eval::EvalReport> ours, baseline;
};
BatchScores scoreBatch(const std::filesystem::path& dataset, const std::filesystem::path& out, const BatchResult& batch,
                       const std::filesystem::path& baseline_dir, int last_step = -1,
                       const io::ScanFrame& frame = {});

std::string reportMarkdown(const ReportInput& input);
std::string reportJson(const ReportInput& input);

// Each metric by step index k (pooled over scenes), the engine beside the no-motion baseline, as a PNG:
// Semantic Label and AP50 (nyu40), Instance Transfer, moved-object IT (all, and objects under 300 points),
// unlabelled and wrong-instance rates, change-report precision and recall. Returns false (and writes
// nothing) when `input.ours` has no step to plot. Throws IoError naming the path when it cannot be written.
bool writeByStepPlot(const ReportInput& input, const std::filesystem::path& png);

}  // namespace rescan::pipeline
