// rescan batch <dataset> --out <dir> [--jobs N] [--shard i/n]: every scene (or a shard of them), resumable,
// one failing scene reported while the rest finish; then the evaluation, the no-motion baseline beside it,
// and <dir>/report.md + report.json (a shard: report.shard-<i>-of-<n>.md + .json, merged by `rescan report`).
// Exit code 3 when some scenes failed.
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "engine/cli/batch_command.h"
#include "engine/cli/commands.h"
#include "engine/cli/eval_text.h"
#include "engine/cli/pipeline_options.h"
#include "engine/core/error.h"
#include "engine/core/fs.h"
#include "engine/core/text.h"
#include "engine/gpu/context.h"
#include "engine/pipeline/batch.h"
#include "engine/pipeline/report.h"
#include "engine/pipeline/shards.h"
#include "engine/store/dataset.h"
#include "engine/store/output_folder.h"

namespace rescan::cli {

std::string durationText(double s) {
  if (s < 0) return "?";
  char b[32];
  const long t = static_cast<long>(s + 0.5);
  if (t >= 3600) std::snprintf(b, sizeof b, "%ldh%02ldm", t / 3600, (t % 3600) / 60);
  else if (t >= 60) std::snprintf(b, sizeof b, "%ldm%02lds", t / 60, t % 60);
  else std::snprintf(b, sizeof b, "%lds", t);
  return b;
}

std::string machineText() {
  std::string model;
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("model name", 0) == 0) {
      model = line.substr(line.find(':') + 2);
      break;
    }
  return std::to_string(std::thread::hardware_concurrency()) + " cores" + (model.empty() ? "" : ", " + model);
}

std::function<void(const pipeline::BatchProgress&)> batchProgressPrinter(std::string prefix) {
  if (globalOptions().quiet) return {};
  const bool tty = isatty(fileno(stderr)) != 0;
  return [tty, prefix = std::move(prefix)](const pipeline::BatchProgress& s) {
    char head[200];
    const std::string what = text::printable(s.event.text());
    std::snprintf(head, sizeof head, "[%sscenes %zu/%zu%s, steps %zu/%zu, %s, ETA %s]", prefix.c_str(), s.scenes_done,
                  s.scenes_total, s.scenes_failed ? (", " + std::to_string(s.scenes_failed) + " failed").c_str() : "",
                  s.steps_done, s.steps_total, durationText(s.elapsed).c_str(), durationText(s.eta).c_str());
    const bool final_line = s.event.stage.rfind("failed", 0) == 0;
    if (tty && !final_line)
      std::fprintf(stderr, "\r\033[K%s %s", head, what.c_str());
    else
      std::fprintf(stderr, "%srescan: %s %s\n", tty ? "\r\033[K" : "", head, what.c_str());
  };
}

void endProgressLine() {
  if (!globalOptions().quiet && isatty(fileno(stderr))) std::fprintf(stderr, "\r\033[K");
}

void runBatchCommand(const BatchOptions& o) {
  store::refuseOutputInInputs(o.out, {.folders = {o.dataset}, .apart = {}});
  // A broken scene (folder, steps, equivalences, truth) fails alone; the others run and are reported.
  store::Dataset ds = store::openDataset(o.dataset, store::SceneProblems::kRecord);
  ds.classes = classesOption(o.classes, ds.classes);
  const std::filesystem::path out = o.out;
  const std::filesystem::path baseline_dir = o.no_baseline ? std::filesystem::path() : out / "baseline";
  pipeline::BatchParams p;
  p.scenes = o.scenes;
  std::tie(p.shard_index, p.shard_count) = pipeline::parseShard(o.shard);
  // Shards of one batch share the folder (store::OutputShard): each writes report.shard-<i>-of-<n>.*, and
  // `rescan report` merges them into report.md (engine/pipeline/shards.h).
  const bool sharded = p.shard_count > 1;
  const std::string suffix = sharded ? pipeline::shardSuffix(p.shard_index, p.shard_count) : "";
  std::optional<store::OutputLock> lock;
  if (sharded)
    lock.emplace(out, store::OutputShard{.index = p.shard_index,
                                         .count = p.shard_count,
                                         .owned = pipeline::shardOutputs(pipeline::batchScenes(ds, p), out,
                                                                         o.no_eval ? std::filesystem::path() : baseline_dir,
                                                                         p.shard_index, p.shard_count)});
  else
    lock.emplace(out);
  p.scene = sceneRunParams(o.pipeline, o.input, !o.no_resume, &o.pictures);
  p.jobs = o.jobs;
  p.check_scoring_inputs = !o.no_eval;
  if (globalOptions().device != "cpu") p.open_device = [] { return openDevice(); };
  p.progress = batchProgressPrinter("");
  const pipeline::BatchResult r = pipeline::runBatch(ds, o.out, p);
  endProgressLine();

  pipeline::ReportInput report;
  report.dataset = o.dataset;
  report.command = o.command;
  report.machine = machineText();
  report.batch = &r;
  report.classes = ds.classes;
  if (sharded) report.shard = pipeline::reportShard(ds, p, !o.no_eval, !o.no_baseline);
  for (const auto& s : r.scenes) {  // link each scene's contact sheet (the last picture written)
    std::vector<std::string> links;
    if (s.ok && !s.result.pictures.empty())
      links.push_back(std::filesystem::relative(s.result.pictures.back(), o.out).string());
    report.pictures.push_back(std::move(links));
  }
  bool scoring_failed = false;
  if (!o.no_eval) {
    try {
      auto scores = pipeline::scoreBatch(o.dataset, o.out, r, baseline_dir, -1, p.scene.frame);
      report.ours = std::move(scores.ours);
      report.baseline = std::move(scores.baseline);
    } catch (const IoError& e) {  // the report is still written, without scores
      scoring_failed = true;
      std::fprintf(stderr, "rescan: error: batch scoring failed: %s\n", text::printable(e.what()).c_str());
    }
  }
  const std::string plot = "report_by_step" + suffix + ".png";
  if (pipeline::writeByStepPlot(report, out / plot)) report.by_step_plot = plot;
  const std::string stage_plot = "report_stage_times" + suffix + ".png";
  if (pipeline::writeStageTimesPlot(report, out / stage_plot)) report.stage_plot = stage_plot;
  fs::writeFileAtomic(out / ("report" + suffix + ".json"), pipeline::reportJson(report));
  fs::writeFileAtomic(out / ("report" + suffix + ".md"), pipeline::reportMarkdown(report));

  std::printf("rescan batch: %zu scenes (shard %s), %zu failed, %s, peak memory %.0f MiB\n", r.scenes.size(),
              o.shard.c_str(), r.failed, durationText(r.seconds).c_str(), static_cast<double>(r.peak_rss_bytes) / 1048576.0);
  std::printf("  %-28s %6s %8s %9s %9s  %s\n", "scene", "steps", "resumed", "seconds", "device", "status");
  for (const auto& s : r.scenes)
    std::printf("  %-28s %6zu %8zu %9.1f %9s  %s\n", s.scene.c_str(), s.ok ? s.result.steps.size() : 0,
                s.ok ? s.result.resumed : 0, s.ok ? s.result.seconds : 0.0, s.device.c_str(),
                s.ok ? "ok" : ("FAILED: " + text::printable(s.error)).c_str());
  if (report.ours) std::cout << "\nRescan engine\n" << overallTable(*report.ours);
  if (report.baseline) std::cout << "\nNo-motion baseline\n" << overallTable(*report.baseline);
  std::cout << "\n  report " << (out / ("report" + suffix + ".md")).string() << "\n";
  if (sharded) std::cout << "  when every shard is done: rescan report " << out.string() << "\n";
  if (r.failed || scoring_failed) globalOptions().exit_code = 3;
}

void addBatchCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("batch", "Every scene of a dataset: resumable, parallel, sharded, with a report");
  auto o = std::make_shared<BatchOptions>();
  cmd->add_option("dataset", o->dataset, "Dataset root (scene_list.txt, <scene>/gt_segmentation/)")->required();
  cmd->add_option("--out", o->out,
                  "Output folder: <out>/<scene>/..., report.md, report.json (a shard: report.shard-<i>-of-<n>.md, .json)")
      ->required();
  cmd->add_option("--jobs", o->jobs, "Scenes processed at once (stages are parallel inside each)")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  cmd->add_option("--shard", o->shard,
                  "This machine's part i/n of the scene list (scenes p with p mod n = i-1); shards share --out, "
                  "`rescan report <out>` merges their reports")
      ->capture_default_str();
  cmd->add_option("--scene", o->scenes, "Only this scene (repeatable)");
  cmd->add_flag("--no-resume", o->no_resume, "Recompute finished steps instead of skipping them");
  cmd->add_flag("--no-eval", o->no_eval, "Do not evaluate against the ground truth");
  cmd->add_flag("--no-baseline", o->no_baseline, "Do not run the no-motion baseline for comparison");
  addPipelineOptions(cmd, o->pipeline);
  addPictureOptions(cmd, o->pictures);
  addClassesOption(cmd, o->classes);
  addScanOptions(cmd, o->input);
  cmd->callback([o] {
    o->command = globalOptions().command_line;
    runBatchCommand(*o);
  });
}

}  // namespace rescan::cli
