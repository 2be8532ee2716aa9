// rescan step --model <store> --scan <ply> --out <dir>: one inductive step on any scan, no ground truth
// needed. Writes <dir>/segmented.ply (reference layout, input point order), <dir>/model/ (the updated
// store), <dir>/step.json (stage times and the change report) and <dir>/pictures/step<k>_*.png (input,
// predicted instances, model completion, changes), and prints the change report.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "engine/cli/commands.h"
#include "engine/cli/pipeline_options.h"
#include "engine/cli/scan_input.h"
#include "engine/cli/step_text.h"
#include "engine/core/error.h"
#include "engine/core/fs.h"
#include "engine/core/log.h"
#include "engine/gpu/context.h"
#include "engine/io/ply.h"
#include "engine/pipeline/pictures.h"
#include "engine/pipeline/scene_run.h"
#include "engine/store/model_store.h"
#include "engine/store/output_folder.h"

namespace rescan::cli {
namespace {

namespace stdfs = std::filesystem;

struct StepOptions {
  std::string model, scan, out, previous;
  ScanOptions input;
  PictureOptions pictures;
  PipelineOptions pipeline;
};

void runStepCommand(const StepOptions& o) {
  store::OutputInputs inputs{.folders = {o.model}, .apart = {o.model, o.scan}};
  if (!o.previous.empty()) inputs.apart.push_back(o.previous);
  store::refuseOutputInInputs(o.out, inputs);
  const store::OutputLock lock(o.out);  // one run per output folder; debris of crashed runs removed
  const TemporalModel model = store::loadModel(o.model);
  if (model.arrangements.empty())
    throw IoError(o.model + ": model store has no arrangement (write the first one with rescan init)");
  const ScanInput in = loadScan(o.scan, o.input);
  // The previous segmented scan: given, or segmented.ply beside a store written by an earlier `rescan step`.
  std::string previous = o.previous;
  if (previous.empty()) {
    const stdfs::path beside = stdfs::path(o.model).lexically_normal().parent_path() / "segmented.ply";
    std::error_code ec;
    if (stdfs::path(o.model).filename() == "model" && stdfs::is_regular_file(beside, ec)) previous = beside.string();
  }
  PointCloud prev;
  if (!previous.empty()) {
    prev = loadLabelledCloud(previous, o.input);
    // An earlier step's segmented scan in its scan's frame: into the model's, with the record beside it.
    const stdfs::path record = stdfs::path(previous).parent_path() / "step.json";
    std::error_code ec;
    if (stdfs::is_regular_file(record, ec))
      prev = pipeline::predictionInModelFrame(std::move(prev), pipeline::parseStepRecord(fs::readFile(record), record.string()));
  } else
    log::warn("rescan step: no --previous segmented scan; every label is derived from the model (unmoved objects "
              "may lose points at their borders)");
  const auto ctx = openDevice();
  pipeline::StepInput si;
  si.model = &model;
  si.scan = &in.cloud;
  si.previous_scan = previous.empty() ? nullptr : &prev;
  si.scan_name = o.scan;
  if (!globalOptions().quiet)
    si.on_stage = [](std::string_view stage) { std::fprintf(stderr, "rescan: step: %.*s\n", int(stage.size()), stage.data()); };
  const pipeline::StepResult r = pipeline::runStepOnDistinctPoints(si, ctx.get(), stepParams(o.pipeline));

  const int k = r.arrangement.step;
  const pipeline::OutputFrame frame = outputFrame(o.pipeline);
  pipeline::StepRecord rec = pipeline::makeStepRecord(r, "", k, o.scan, in.cloud.size(), frame);
  rec.mesh_vertices = in.sampled_from_mesh;
  const stdfs::path out = o.out;
  pipeline::PredictionTarget target;
  if (inputLabelNames(o.pipeline)) target.label_names = io::labelNamesOrDefault(in.label_names);
  if (in.sampled_from_mesh) target.mesh = &in.mesh;
  pipeline::writePrediction(out / "segmented.ply", r, in.cloud, frame, target, o.input.frame());
  fs::writeFileAtomic(out / "step.json", pipeline::stepRecordJson(rec, model.classes));
  store::saveModel(r.model, out / "model");
  std::vector<stdfs::path> pictures;
  if (!o.pictures.none) {
    if (si.on_stage) si.on_stage("pictures");
    pipeline::StepPictureWriter writer(ctx.get(), o.pictures.width, o.pictures.height, o.out);
    pipeline::StepPictureSpec spec;
    spec.step = k;
    spec.prediction = &r.segmented;
    spec.model = &r.model;
    spec.caption = "step " + std::to_string(k);
    pictures = writer.write(spec, out / "pictures", "");
  }
  std::cout << "rescan step " << rec.k << " on " << r.device << ": " << stepSummary(rec) << "\n"
            << changeTable(rec, model.classes) << "  segmented " << (out / "segmented.ply").string() << "\n  model     "
            << (out / "model").string() << "\n  record    " << (out / "step.json").string() << "\n";
  if (!pictures.empty()) std::cout << "  pictures  " << (out / "pictures").string() << " (" << pictures.size() << " PNG)\n";
}

}  // namespace

void addStepCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("step", "One inductive step: segment a new scan with a model, update the model");
  auto o = std::make_shared<StepOptions>();
  cmd->add_option("--model", o->model, "Model store (from rescan init, or <dir>/model of an earlier step)")->required();
  cmd->add_option("--scan", o->scan, "The new scan (PLY point cloud or mesh)")->required();
  cmd->add_option("--out", o->out, "Output folder: segmented.ply, step.json, model/, pictures/")->required();
  cmd->add_option("--previous", o->previous,
                  "The previous step's segmented scan (for step 1: the labelled first scan); default: "
                  "segmented.ply beside --model when it is <dir>/model");
  addScanOptions(cmd, o->input);
  addPictureOptions(cmd, o->pictures);
  addPipelineOptions(cmd, o->pipeline);
  cmd->callback([o] { runStepCommand(*o); });
}

}  // namespace rescan::cli
