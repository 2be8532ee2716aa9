// rescan eval <dataset> <predictions>: the paper's three metrics plus the moved-object metric and the
// failure scores (docs/eval_format.md), as tables (stdout) and optionally every number as JSON. rescan export-eval: the ScanNet text layout.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "engine/cli/commands.h"
#include "engine/cli/eval_text.h"
#include "engine/core/fs.h"
#include "engine/eval/evaluate.h"
#include "engine/eval/export.h"
#include "engine/store/output_folder.h"

namespace rescan::cli {
namespace {

struct EvalOptions {
  std::string dataset, predictions, json, variant = "all";
  std::vector<std::string> scenes;
  std::uint64_t min_points = 100;
  bool no_truth = false;
  bool per_step = true;
  std::string equivalences = "step";
};

std::string fmt(double v) { return fmt3(v); }

eval::ProgressFn progressToStderr() {
  if (globalOptions().quiet) return {};
  return [](const std::string& line) { std::fprintf(stderr, "rescan: %s\n", line.c_str()); };
}

void line(std::ostringstream& os, const char* f, auto... args) {
  char b[512];
  std::snprintf(b, sizeof b, f, args...);
  os << b;
}

std::string movedText(const eval::InstanceTransferResult& it) {
  if (it.scans_with_truth == 0) return "-";
  return fmt(it.moved_mean) + " (" + std::to_string(it.moved_instances) + ")";
}

std::string renderReport(const eval::EvalReport& r, const EvalOptions& o) {
  std::ostringstream os;
  const auto& ov = r.overall;
  std::size_t scenes = r.scenes.size();
  line(os, "rescan eval: %zu scans of %zu scene%s, %llu points\n  ground truth  %s\n  predictions   %s\n\n", ov.scans,
       scenes, scenes == 1 ? "" : "s", static_cast<unsigned long long>(ov.points), o.dataset.c_str(),
       o.predictions.c_str());

  os << overallTable(r);
  os << "\n" << byStepTable(r);

  // Per scene and per step.
  auto scopeHeader = [&](const char* title, bool step) {
    line(os, "\n%-24s%s", title, step ? " step" : "scans");
    for (const auto& v : ov.variants)
      line(os, " %12s %12s", ("SL-" + v.variant).c_str(), ("AP50-" + v.variant).c_str());
    line(os, " %8s  %s\n", "IT", "moved (instances)");
  };
  auto scopeRow = [&](const eval::ScopeResult& s, bool step) {
    line(os, "  %-22s%5d", s.scene.c_str(), step ? s.k : static_cast<int>(s.scans));
    for (const auto& v : s.variants)
      line(os, " %12s %12s", fmt(v.semantic_label.mean_iou).c_str(), fmt(v.semantic_instance.ap50).c_str());
    line(os, " %8s  %s\n", fmt(s.instance_transfer.mean).c_str(), movedText(s.instance_transfer).c_str());
  };
  scopeHeader("Per scene", false);
  for (const auto& s : r.scenes) scopeRow(s, false);
  if (o.per_step) {
    scopeHeader("Per step", true);
    for (const auto& s : r.steps) scopeRow(s.metrics, true);
  }

  // Per class, per variant: only classes seen in GT or predictions.
  for (const auto& v : ov.variants) {
    line(os, "\n%-31s %7s %10s %10s %10s %7s %7s %7s %8s %10s\n", ("Per class (" + v.variant + ")").c_str(), "IoU",
         "TP", "FP", "FN", "AP", "AP50", "AP25", "GT inst", "pred inst");
    for (const auto& c : v.semantic_label.classes) {
      const eval::ClassAp* ap = nullptr;
      for (const auto& a : v.semantic_instance.classes)
        if (a.class_id == c.class_id) ap = &a;
      const bool seen = c.tp + c.fp + c.fn > 0 || (ap && (ap->gt_instances || ap->pred_instances));
      if (!seen) continue;
      line(os, "  %3d %-24s %7s %10llu %10llu %10llu %7s %7s %7s %8s %10s\n", c.class_id, c.name.c_str(),
           fmt(c.iou).c_str(), static_cast<unsigned long long>(c.tp), static_cast<unsigned long long>(c.fp),
           static_cast<unsigned long long>(c.fn), ap ? fmt(ap->ap).c_str() : "", ap ? fmt(ap->ap50).c_str() : "",
           ap ? fmt(ap->ap25).c_str() : "", ap ? std::to_string(ap->gt_instances).c_str() : "",
           ap ? std::to_string(ap->pred_instances).c_str() : "");
    }
  }
  os << "\nIoU and AP: higher is better, '-' = undefined. SL = Semantic Label, AP50 = Semantic Instance, IT =\n"
        "Instance Transfer. GT instances and predicted masks under "
     << r.min_region_size << " points are not counted in AP.\n";
  if (r.sequence_equivalences)
    os << "Equivalences: every step's lines of a scene united (--equivalences sequence), not the paper's metric.\n";
  return os.str();
}

void runEval(const EvalOptions& o) {
  eval::DatasetEvalParams p;
  p.metrics.variants = eval::variantsByName(o.variant);
  p.metrics.min_region_size = o.min_points;
  p.scenes = o.scenes;
  p.use_truth = !o.no_truth;
  p.sequence_equivalences = o.equivalences == "sequence";
  p.progress = progressToStderr();
  const eval::EvalReport report = eval::evaluateDataset(o.dataset, o.predictions, p);
  if (!o.json.empty()) fs::writeFileAtomic(o.json, eval::toJson(report) + "\n");
  std::cout << renderReport(report, o);
}

}  // namespace

void addEvalCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("eval",
                                 "Score predictions against a dataset's ground truth: Semantic Label, Semantic "
                                 "Instance, Instance Transfer and moved-object Instance Transfer (steps k >= 1), overall, "
                                 "per scene and by step; moved IT by object size, unlabelled and wrong-instance rates, "
                                 "and the change report (step records beside the predictions) against truth.json");
  auto o = std::make_shared<EvalOptions>();
  cmd->add_option("dataset", o->dataset, "Dataset root (scene_list.txt, <scene>/gt_segmentation/)")->required();
  cmd->add_option("predictions", o->predictions,
                  "Folder of <scene>_<k>.ply (or <scene>/<scene>_<k>.ply), one point per GT point in GT order")
      ->required();
  cmd->add_option("--json", o->json, "Also write every number (per class, step and scene) to this JSON file");
  cmd->add_option("--scene", o->scenes, "Evaluate only this scene (repeatable)");
  cmd->add_option("--variant", o->variant, "Class sets: nyu40 (the paper's), scannet (20 / 18 classes) or all")
      ->check(CLI::IsMember({"nyu40", "scannet", "all"}))
      ->capture_default_str();
  cmd->add_option("--min-points", o->min_points, "Minimum instance / mask size for AP (ScanNet: 100)")
      ->capture_default_str();
  cmd->add_flag("--no-truth", o->no_truth, "Ignore truth.json (no moved-object metric)");
  cmd->add_option("--equivalences", o->equivalences,
                  "step: each step's equivalence file (the paper's metric); sequence: every step's lines of the "
                  "scene united, so an interchangeable copy keeps its credit after the other left (a diagnostic)")
      ->check(CLI::IsMember({"step", "sequence"}))
      ->capture_default_str();
  cmd->add_flag("!--no-steps", o->per_step, "Leave the per-step table out");
  cmd->callback([o] { runEval(*o); });
}

void addExportEvalCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("export-eval",
                                 "Write GT and predictions in the ScanNet evaluation text layout "
                                 "(docs/eval_format.md) for outside evaluation scripts");
  struct Options {
    std::string dataset, predictions, out;
    std::vector<std::string> scenes;
  };
  auto o = std::make_shared<Options>();
  cmd->add_option("dataset", o->dataset, "Dataset root")->required();
  cmd->add_option("predictions", o->predictions, "Folder of <scene>_<k>.ply predictions")->required();
  cmd->add_option("--out", o->out, "Output folder")->required();
  cmd->add_option("--scene", o->scenes, "Export only this scene (repeatable)");
  cmd->callback([o] {
    eval::ExportParams p;
    p.scenes = o->scenes;
    p.progress = progressToStderr();
    store::refuseOutputInInputs(o->out, {.folders = {o->dataset, o->predictions}, .apart = {}});
    const store::OutputLock lock(o->out);
    const auto s = eval::exportEval(o->dataset, o->predictions, o->out, p);
    std::cout << "rescan export-eval: " << s.scans << " scans, " << s.masks << " predicted masks -> " << o->out << "\n";
  });
}

}  // namespace rescan::cli
