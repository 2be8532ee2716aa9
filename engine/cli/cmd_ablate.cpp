// rescan ablate <dataset> --out <dir>: the paper's Table 2 on a dataset. Each row (no coverage, no geometry,
// no intersection, no hysteresis, full) is a whole batch into <dir>/<row>/, resumable like `rescan batch`;
// the table goes to stdout and to <dir>/ablation.md + ablation.json.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "engine/cli/batch_command.h"
#include "engine/cli/commands.h"
#include "engine/cli/pipeline_options.h"
#include "engine/core/fs.h"
#include "engine/gpu/context.h"
#include "engine/pipeline/ablation.h"
#include "engine/store/dataset.h"

namespace rescan::cli {

void addAblateCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "ablate", "The paper's Table 2: the full method and each arrangement term left out, as a table");
  struct Options {
    std::string dataset, out, classes;
    std::vector<std::string> rows, scenes;
    int jobs = 1;
    bool no_resume = false, no_baseline = false;
    PipelineOptions pipeline;
    ScanOptions input;
  };
  auto o = std::make_shared<Options>();
  cmd->add_option("dataset", o->dataset, "Dataset root (scene_list.txt, <scene>/gt_segmentation/)")->required();
  cmd->add_option("--out", o->out, "Output folder: <out>/<row>/<scene>/..., ablation.md, ablation.json")->required();
  cmd->add_option("--row", o->rows,
                  "Only this row (repeatable): no-coverage, no-geometry, no-intersection, no-hysteresis, full, arrangement");
  cmd->add_option("--scene", o->scenes, "Only this scene (repeatable)");
  cmd->add_option("--jobs", o->jobs, "Scenes processed at once (stages are parallel inside each)")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  cmd->add_flag("--no-resume", o->no_resume, "Recompute finished steps instead of skipping them");
  cmd->add_flag("--no-baseline", o->no_baseline, "Do not score the no-motion baseline beside the rows");
  addClassesOption(cmd, o->classes);
  addPipelineOptions(cmd, o->pipeline);
  addScanOptions(cmd, o->input);
  cmd->callback([o] {
    store::Dataset ds = store::openDataset(o->dataset);
    ds.classes = classesOption(o->classes, ds.classes);
    pipeline::AblationParams p;
    if (!o->rows.empty()) p.rows = pipeline::ablationRowsByName(o->rows);
    p.batch.scene = sceneRunParams(o->pipeline, o->input, !o->no_resume, nullptr);
    p.batch.scenes = o->scenes;
    p.batch.jobs = o->jobs;
    if (globalOptions().device != "cpu") p.batch.open_device = [] { return openDevice(); };
    p.baseline = !o->no_baseline;
    std::string current;
    std::function<void(const pipeline::BatchProgress&)> printer;
    p.progress = [&](const std::string& row, const pipeline::BatchProgress& s) {
      if (row != current) {
        current = row;
        printer = batchProgressPrinter(row + ": ");
      }
      if (printer) printer(s);
    };
    const pipeline::AblationResult r = pipeline::runAblation(ds, o->out, p);
    endProgressLine();
    const std::string command = globalOptions().command_line, machine = machineText();
    const std::filesystem::path out = o->out;
    const std::string md = pipeline::ablationMarkdown(r, command, machine);
    fs::writeFileAtomic(out / "ablation.json", pipeline::ablationJson(r, command, machine));
    fs::writeFileAtomic(out / "ablation.md", md);
    std::cout << md << "\n  table " << (out / "ablation.md").string() << "\n";
    for (const auto& row : r.rows)
      if (row.batch.failed) globalOptions().exit_code = 3;
  });
}

}  // namespace rescan::cli
