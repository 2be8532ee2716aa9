#pragma once
// The paper's Table 2 on any dataset (docs/run_format.md, "rescan ablate"): the full method and one row per
// arrangement term left out, each a complete batch run into its own folder and scored like `rescan eval`,
// beside the no-motion baseline. Every row but the last is the whole pipeline with the row's terms; a term
// left out is also left out of the passes after the arrangement where they apply its idea (step.h,
// StepParams). The last row, "arrangement", is the full method's arrangement alone (passes off). Rows resume
// like batches.
//
// Layout under <out>/: <row>/<scene>/... (scene_run.h, pictures off), baseline/, ablation.md, ablation.json.
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "engine/arrange/energy.h"
#include "engine/eval/metrics.h"
#include "engine/pipeline/batch.h"

namespace rescan::pipeline {

struct AblationRow {
  std::string name;                // folder and key: "full", "no-coverage", ...
  std::string label;               // table text: "full method", "no coverage term", ...
  arrange::TermSwitches enabled;   // the arrangement terms this row keeps
  bool passes = true;              // the passes after the arrangement (engine/arrange: rescue, lookalikes, carry)
};

// The paper's rows in its order: no coverage, no geometry, no intersection, no hysteresis, full; then
// "arrangement" (full, without the passes).
std::vector<AblationRow> paperAblationRows();
// Those rows whose names are listed (any order kept as given). Throws InvalidArgument naming an unknown row.
std::vector<AblationRow> ablationRowsByName(const std::vector<std::string>& names);

struct AblationParams {
  BatchParams batch;                 // pipeline parameters, scenes, jobs; each row's switches replace
                                     // batch.scene.step.arrange.enabled, its `passes` the passes' enabled
                                     // flags (rows with passes keep them as given); pictures are always off
  std::vector<AblationRow> rows = paperAblationRows();
  bool baseline = true;              // also score the no-motion baseline
  // Called as each row starts ("no-coverage", ...) and with every batch progress event of that row.
  std::function<void(const std::string& row, const BatchProgress&)> progress;
};

struct AblationRowResult {
  AblationRow row;
  BatchResult batch;
  std::optional<eval::EvalReport> report;  // absent when no scene finished a later step
};

struct AblationResult {
  std::vector<AblationRowResult> rows;     // in AblationParams::rows order
  std::optional<eval::EvalReport> baseline;
  double seconds = 0.0;
};

// Runs every row. A scene failing in one row is recorded in that row's batch (and left out of its score);
// throws InvalidArgument for bad parameters, IoError for an unreadable dataset.
AblationResult runAblation(const store::Dataset& dataset, const std::filesystem::path& out, const AblationParams& params);

// The table: one line per row (and the baseline, and the paper's published rows for reference) with the
// paper's variant (NYU40) Semantic Label, AP50, Instance Transfer and moved-object Instance Transfer, and
// the mean step time. `command` and `machine` are recorded above it.
std::string ablationMarkdown(const AblationResult& result, const std::string& command, const std::string& machine);
std::string ablationJson(const AblationResult& result, const std::string& command, const std::string& machine);

// The paper's Table 2 (its own dataset): Semantic Label, AP50, Instance Transfer per row name.
struct PaperAblationNumbers {
  const char* row;
  double semantic_label, ap50, instance_transfer;
};
std::vector<PaperAblationNumbers> paperAblationNumbers();

}  // namespace rescan::pipeline
