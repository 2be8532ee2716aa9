// rescan run <dataset> <scene> --out <dir>: the model from step 0's ground truth, then every later step of
// the scene; predictions, step records and the model store under <dir>/<scene>/ (pipeline/scene_run.h),
// then, where ground truth is there, the metrics beside the no-motion baseline's.
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "engine/cli/commands.h"
#include "engine/cli/eval_text.h"
#include "engine/cli/pipeline_options.h"
#include "engine/cli/step_text.h"
#include "engine/core/error.h"
#include "engine/core/fs.h"
#include "engine/core/text.h"
#include "engine/eval/baseline.h"
#include "engine/eval/evaluate.h"
#include "engine/gpu/context.h"
#include "engine/pipeline/scene_run.h"
#include "engine/store/dataset.h"
#include "engine/store/output_folder.h"

namespace rescan::cli {
namespace {

struct RunOptions {
  std::string dataset, scene, out, classes;
  bool no_resume = false, no_eval = false, no_baseline = false;
  PipelineOptions pipeline;
  PictureOptions pictures;
  ScanOptions input;
};

void runRun(const RunOptions& o) {
  store::refuseOutputInInputs(o.out, {.folders = {o.dataset}, .apart = {}});
  const store::Dataset ds = store::openDataset(o.dataset, store::SceneProblems::kRecord);  // other scenes may be broken
  const store::Scene* scene = ds.find(o.scene);
  if (!scene) throw InvalidArgument("rescan run: scene " + text::quoted(o.scene) + " is not in " + o.dataset + "/scene_list.txt");
  if (!scene->problem.empty()) throw IoError(scene->problem);
  const store::OutputLock lock(o.out);
  const auto ctx = openDevice();
  pipeline::SceneRunParams p = sceneRunParams(o.pipeline, o.input, !o.no_resume, &o.pictures);
  if (!globalOptions().quiet)
    p.progress = [](const pipeline::SceneProgress& e) { std::fprintf(stderr, "rescan: %s\n", e.text().c_str()); };
  const ClassTable classes = classesOption(o.classes, ds.classes);
  const pipeline::SceneRunResult r = pipeline::runScene(*scene, classes, o.out, ctx.get(), p);

  std::cout << "rescan run: " << r.scene << ", " << r.steps.size() << " steps on " << deviceLabel(ctx.get());
  if (r.resumed) std::cout << " (" << r.resumed << " finished before, resumed)";
  std::cout << ", " << fmt3(r.seconds) << " s\n";
  for (const auto& s : r.steps) {
    std::cout << "  step " << s.k << ": " << stepSummary(s) << "\n" << changeTable(s, classes);
  }
  std::cout << "  predictions " << r.predictions.string() << "\n  model       "
            << pipeline::sceneModelPath(o.out, r.scene).string() << "\n";
  if (!r.pictures.empty()) std::cout << "  pictures    " << (r.dir / "pictures").string() << ", sheet " << r.pictures.back().string() << "\n";
  if (o.no_eval || scene->steps.size() < 2) return;

  eval::DatasetEvalParams ep;
  ep.scenes = {r.scene};
  // <out>, not <out>/<scene>/predictions: the step records beside the predictions are found there, and the
  // change report is scored and set beside the truth (docs/eval_format.md, "Change report").
  const eval::EvalReport report = eval::evaluateDataset(o.dataset, o.out, ep);
  fs::writeFileAtomic(r.dir / "eval.json", eval::toJson(report) + "\n");
  std::cout << "\nRescan (" << (r.dir / "eval.json").string() << ")\n" << overallTable(report);
  if (o.no_baseline) return;
  eval::BaselineRunParams bp;
  bp.scenes = {r.scene};
  bp.frame = p.frame;
  const std::filesystem::path bdir = r.dir / "baseline";
  eval::runStaticBaseline(o.dataset, bdir, bp);
  const eval::EvalReport base = eval::evaluateDataset(o.dataset, bdir, ep);
  fs::writeFileAtomic(r.dir / "baseline_eval.json", eval::toJson(base) + "\n");
  std::cout << "\nNo-motion baseline (" << (r.dir / "baseline_eval.json").string() << ")\n" << overallTable(base);
}

}  // namespace

void addRunCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "run", "Segment every later scan of one scene inductively from its step-0 ground truth, then evaluate");
  auto o = std::make_shared<RunOptions>();
  cmd->add_option("dataset", o->dataset, "Dataset root (scene_list.txt, <scene>/gt_segmentation/)")->required();
  cmd->add_option("scene", o->scene, "Scene folder name")->required();
  cmd->add_option("--out", o->out, "Output folder: <out>/<scene>/{predictions,steps,model,pictures}")->required();
  cmd->add_flag("--no-resume", o->no_resume, "Start again from step 0 even where finished steps are found");
  cmd->add_flag("--no-eval", o->no_eval, "Do not evaluate against the ground truth");
  cmd->add_flag("--no-baseline", o->no_baseline, "Do not run the no-motion baseline for comparison");
  addClassesOption(cmd, o->classes);
  addPipelineOptions(cmd, o->pipeline);
  addPictureOptions(cmd, o->pictures);
  addScanOptions(cmd, o->input);
  cmd->callback([o] { runRun(*o); });
}

}  // namespace rescan::cli
