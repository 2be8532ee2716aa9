#pragma once
// The batch driver behind `rescan batch` and `rescan demo`: runs the scenes, evaluates them beside the
// no-motion baseline, writes <out>/report.md and report.json and prints the summary.
#include <functional>
#include <string>
#include <vector>

#include "engine/cli/pipeline_options.h"
#include "engine/pipeline/batch.h"

namespace rescan::cli {

struct BatchOptions {
  std::string dataset, out, shard = "1/1", classes;
  std::vector<std::string> scenes;
  int jobs = 1;
  bool no_resume = false, no_eval = false, no_baseline = false;
  PipelineOptions pipeline;
  PictureOptions pictures;
  ScanOptions input;
  std::string command;  // recorded in the report
};

// "2 cores, AMD EPYC 7B13" for reports; "1h02m", "3m05s", "42s" ("?" when negative).
std::string machineText();
std::string durationText(double seconds);
// The progress display of batch-like commands on stderr (nothing with --quiet): one rewritten line on a
// terminal, plain lines otherwise. `prefix` starts the bracket, e.g. "no-coverage: ".
std::function<void(const pipeline::BatchProgress&)> batchProgressPrinter(std::string prefix);
void endProgressLine();  // clears the rewritten line on a terminal

// Sets globalOptions().exit_code to 3 when some scenes failed.
void runBatchCommand(const BatchOptions& options);

}  // namespace rescan::cli
