#pragma once
// Each `rescan` subcommand lives in its own cmd_<name>.cpp and registers itself on the app here.
// Commands run inside main's try/catch: throw rescan::IoError / InvalidArgument for bad input (exit 2),
// anything else is an internal failure (exit 1). Commands print results to stdout, progress to stderr.
#include <CLI/CLI.hpp>

#include <string>

namespace rescan::cli {

// Options shared by every command, set before a command's callback runs.
struct GlobalOptions {
  int verbosity = 0;   // -v: info, -vv: debug
  bool quiet = false;  // errors only
  int threads = 0;     // 0 = all cores
  std::string command_line;  // argv joined by spaces (recorded in reports)
  int exit_code = 0;   // returned by main after a command that finished with partial failures (batch: 3)
  std::string device = "auto";  // --device auto|cpu|vulkan: which kernel implementation (gpu::parseDeviceKind)
};
GlobalOptions& globalOptions();

void addInfoCommand(CLI::App& app);
void addInitCommand(CLI::App& app);
void addEvalCommand(CLI::App& app);        // cmd_eval.cpp: rescan eval
void addExportEvalCommand(CLI::App& app);  // cmd_eval.cpp: rescan export-eval
void addBaselineCommand(CLI::App& app);    // cmd_baseline.cpp: rescan baseline static
void addSynthCommand(CLI::App& app);
void addProposeCommand(CLI::App& app);     // cmd_propose.cpp: rescan propose
void addRenderCommand(CLI::App& app);      // cmd_render.cpp: rescan render
void addStepCommand(CLI::App& app);        // cmd_step.cpp: rescan step
void addRunCommand(CLI::App& app);         // cmd_run.cpp: rescan run
void addTrackCommand(CLI::App& app);       // cmd_track.cpp: rescan track (a sequence of own scans)
void addBatchCommand(CLI::App& app);       // cmd_batch.cpp: rescan batch
void addReportCommand(CLI::App& app);      // cmd_report.cpp: rescan report (merges shard reports)
void addDemoCommand(CLI::App& app);        // cmd_demo.cpp: rescan demo
void addAblateCommand(CLI::App& app);      // cmd_ablate.cpp: rescan ablate

// Parses "y" / "z" for --up; throws InvalidArgument otherwise.
bool parseZUp(const std::string& up);

}  // namespace rescan::cli
