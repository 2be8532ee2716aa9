// rescan report <out> [--dataset root]: merges the shard reports of a batch split with --shard i/n into one
// (pipeline::readShardSet), scores every scene again at once as an unsharded batch does (pipeline::scoreBatch
// over the shards' predictions and baseline) and writes <out>/report.md, report.json and report_by_step.png.
// Exit code 2 for a folder without a complete, consistent set of shard reports, 3 when some scenes failed.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "engine/cli/batch_command.h"
#include "engine/cli/commands.h"
#include "engine/cli/eval_text.h"
#include "engine/core/error.h"
#include "engine/core/fs.h"
#include "engine/core/text.h"
#include "engine/pipeline/report.h"
#include "engine/pipeline/shards.h"
#include "engine/store/output_folder.h"

namespace rescan::cli {

void addReportCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "report", "Merge the shard reports of `rescan batch --shard i/n` in one output folder into report.md + report.json");
  struct Options {
    std::string out, dataset;
  };
  auto o = std::make_shared<Options>();
  cmd->add_option("out", o->out, "The shards' output folder (report.shard-<i>-of-<n>.json, <scene>/, baseline/)")
      ->required();
  cmd->add_option("--dataset", o->dataset,
                  "Dataset root, when it is no longer where the shards read it (default: the path in their reports)");
  cmd->callback([o] {
    const std::filesystem::path out = o->out;
    std::error_code ec;
    if (!std::filesystem::is_directory(out, ec))
      throw IoError(text::printable(o->out) + ": no such output folder (give the --out of the sharded batch)");
    // A whole-folder lock: refused while a shard still runs here.
    const store::OutputLock lock(out);
    pipeline::ShardSet set = pipeline::readShardSet(out);
    const std::filesystem::path dataset = o->dataset.empty() ? set.batch.dataset_root : o->dataset;
    store::refuseOutputInInputs(out, {.folders = {dataset}, .apart = {}});
    if (set.batch.scored && !std::filesystem::is_regular_file(dataset / "scene_list.txt", ec))
      throw IoError(text::printable((dataset / "scene_list.txt").string()) +
                    ": the shards' dataset is not there (the scoring reads its ground truth): give --dataset <root>");

    pipeline::ReportInput report;
    report.dataset = o->dataset.empty() ? set.dataset : o->dataset;
    report.command = globalOptions().command_line;
    std::string machines;
    for (const auto& m : set.machines)
      if (!m.empty() && machines.find(m) == std::string::npos) machines += (machines.empty() ? "" : "; ") + m;
    report.machine = machines;
    report.batch = &set.result;
    report.pictures = set.pictures;
    report.merged_shards = set.count;
    bool scoring_failed = false;
    if (set.batch.scored) {
      report.classes = store::openDataset(dataset, store::SceneProblems::kRecord).classes;  // names in the change lists
      try {
        auto scores = pipeline::scoreBatch(dataset, out, set.result,
                                           set.batch.baseline ? out / "baseline" : std::filesystem::path(), -1, {},
                                           pipeline::BaselinePredictions::kRead);
        report.ours = std::move(scores.ours);
        report.baseline = std::move(scores.baseline);
      } catch (const IoError& e) {  // the report is still written, without scores, as batch does
        scoring_failed = true;
        std::fprintf(stderr, "rescan: error: scoring the merged batch failed: %s\n", text::printable(e.what()).c_str());
      }
    }
    if (pipeline::writeByStepPlot(report, out / "report_by_step.png")) report.by_step_plot = "report_by_step.png";
    if (pipeline::writeStageTimesPlot(report, out / "report_stage_times.png")) report.stage_plot = "report_stage_times.png";
    fs::writeFileAtomic(out / "report.json", pipeline::reportJson(report));
    fs::writeFileAtomic(out / "report.md", pipeline::reportMarkdown(report));

    const pipeline::BatchResult& r = set.result;
    std::printf("rescan report: %d shards, %zu scenes, %zu failed, %s in all, peak memory %.0f MiB\n", set.count,
                r.scenes.size(), r.failed, durationText(r.seconds).c_str(),
                static_cast<double>(r.peak_rss_bytes) / 1048576.0);
    std::printf("  %-28s %6s %6s %9s  %s\n", "scene", "shard", "steps", "seconds", "status");
    for (std::size_t i = 0; i < r.scenes.size(); ++i) {
      const auto& s = r.scenes[i];
      std::printf("  %-28s %6zu %6zu %9.1f  %s\n", text::printable(s.scene).c_str(), i % static_cast<std::size_t>(set.count) + 1,
                  s.ok ? s.result.steps.size() : 0, s.ok ? s.result.seconds : 0.0,
                  s.ok ? "ok" : ("FAILED: " + text::printable(s.error)).c_str());
    }
    if (report.ours) std::cout << "\nRescan engine\n" << overallTable(*report.ours);
    if (report.baseline) std::cout << "\nNo-motion baseline\n" << overallTable(*report.baseline);
    std::cout << "\n  report " << (out / "report.md").string() << "\n";
    if (r.failed || scoring_failed) globalOptions().exit_code = 3;
  });
}

}  // namespace rescan::cli
