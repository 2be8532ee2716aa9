// rescan baseline static <dataset> --out <dir>: the no-motion baseline (labels copied from each point's
// nearest neighbour in the previous labelled scan), written as a predictions folder for `rescan eval`.
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "engine/cli/commands.h"
#include "engine/cli/scan_input.h"
#include "engine/eval/baseline.h"
#include "engine/store/output_folder.h"

namespace rescan::cli {

void addBaselineCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("baseline", "Reference predictions to compare the pipeline against");
  cmd->require_subcommand(1);
  auto* st = cmd->add_subcommand(
      "static",
      "No-motion baseline: each point takes the labels of its nearest point (within --max-dist) in the previous "
      "step's labelled scan; step 1 from the GT of step 0, later steps from the baseline's own previous output");
  struct Options {
    std::string dataset, out;
    std::vector<std::string> scenes;
    float max_dist = 0.05f;
    bool step0 = true;
    ScanOptions input;
  };
  auto o = std::make_shared<Options>();
  st->add_option("dataset", o->dataset, "Dataset root (scene_list.txt, <scene>/gt_segmentation/)")->required();
  st->add_option("--out", o->out, "Predictions folder to write: <scene>_<k>.ply")->required();
  st->add_option("--max-dist", o->max_dist, "Label copy radius in metres")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  st->add_option("--scene", o->scenes, "Only this scene (repeatable)");
  st->add_flag("!--no-step0", o->step0, "Do not write <scene>_0.ply (a copy of the given GT of step 0)");
  addScanOptions(st, o->input);
  st->callback([o] {
    store::refuseOutputInInputs(o->out, {.folders = {o->dataset}, .apart = {}});
    const store::OutputLock lock(o->out);
    eval::BaselineRunParams p;
    p.baseline.max_dist = o->max_dist;
    p.scenes = o->scenes;
    p.write_step0 = o->step0;
    p.frame = o->input.frame();
    if (!globalOptions().quiet)
      p.progress = [](const std::string& line) { std::fprintf(stderr, "rescan: %s\n", line.c_str()); };
    const auto s = eval::runStaticBaseline(o->dataset, o->out, p);
    std::cout << "rescan baseline static: " << s.scenes << " scenes, " << s.files << " files -> " << o->out << "\n";
  });
}

}  // namespace rescan::cli
