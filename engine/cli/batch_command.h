#pragma once
// The batch driver behind `rescan batch` and `rescan demo`: runs the scenes, evaluates them beside the
// no-motion baseline, writes <out>/report.md and report.json and prints the summary.
#include <string>
#include <vector>

#include "engine/cli/pipeline_options.h"

namespace rescan::cli {

struct BatchOptions {
  std::string dataset, out, shard = "1/1";
  std::vector<std::string> scenes;
  int jobs = 1;
  bool no_resume = false, no_eval = false, no_baseline = false;
  PipelineOptions pipeline;
  std::string command;  // recorded in the report
};

// Sets globalOptions().exit_code to 3 when some scenes failed.
void runBatchCommand(const BatchOptions& options);

}  // namespace rescan::cli
