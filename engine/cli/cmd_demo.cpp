// rescan demo [--out dir]: the README's main job. Synthesises the tiny preset (a room scanned three times
// while furniture moves), runs the inductive pipeline on it, evaluates it beside the no-motion baseline,
// writes the report and prints where everything is.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "engine/cli/batch_command.h"
#include "engine/cli/commands.h"
#include "engine/synth/dataset_writer.h"

namespace rescan::cli {

void addDemoCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "demo", "Synthesise a small rescanned room, segment every later scan inductively, evaluate, report");
  struct Options {
    std::string out = "out/demo";
    std::uint64_t seed = 1;
  };
  auto o = std::make_shared<Options>();
  cmd->add_option("--out", o->out, "Output folder (data/ is the synthetic dataset, run/ the results)")
      ->capture_default_str();
  cmd->add_option("--seed", o->seed, "Seed of the synthetic room and of the pipeline")->capture_default_str();
  cmd->callback([o] {
    const std::filesystem::path out = o->out;
    const std::filesystem::path data = out / "data";
    if (!globalOptions().quiet) std::fprintf(stderr, "rescan: demo: synthesising the tiny preset into %s\n", data.c_str());
    synth::DatasetParams dp;
    dp.out = data;
    dp.preset = synth::Preset::kTiny;
    dp.seed = o->seed;
    const synth::DatasetSummary s = synth::writeDataset(dp);
    std::printf("rescan demo: %zu scene, %zu scans, %zu points, %zu changes between scans (%.1f s)\n", s.scenes.size(),
                s.scans, s.points, s.changes, s.seconds);
    BatchOptions b;
    b.dataset = data.string();
    b.out = (out / "run").string();
    b.no_resume = true;
    b.pipeline.seed = o->seed;
    b.command = globalOptions().command_line;
    runBatchCommand(b);
    std::printf("\nrescan demo: %s. Dataset %s, results %s (predictions, models, step records), report %s\n",
                globalOptions().exit_code ? "FAILED (see above)" : "done", data.c_str(), (out / "run").c_str(),
                (out / "run" / "report.md").c_str());
  });
}

}  // namespace rescan::cli
