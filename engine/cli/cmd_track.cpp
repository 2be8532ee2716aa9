// rescan track <first scan> <scan> [<scan> ...] --out <dir>: the run of one scene on the user's own files,
// any names, in the order given. The first scan carries instance labels (step 0); every later one is
// segmented inductively (pipeline/scene_run.h: the same runScene as `rescan run`), so each object keeps
// the id it has in the first scan. Writes what `run` writes under <dir>/<name>/ (predictions, step records
// with the change report, model store, pictures without the truth columns) and prints the change report.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "engine/cli/commands.h"
#include "engine/cli/eval_text.h"
#include "engine/cli/pipeline_options.h"
#include "engine/cli/step_text.h"
#include "engine/core/class_table.h"
#include "engine/core/error.h"
#include "engine/core/text.h"
#include "engine/gpu/context.h"
#include "engine/pipeline/scene_run.h"
#include "engine/store/dataset.h"
#include "engine/store/output_folder.h"

namespace rescan::cli {
namespace {

namespace stdfs = std::filesystem;

struct TrackOptions {
  std::vector<std::string> scans;  // the labelled first scan, then the later scans in order
  std::string out, name = "track", classes;
  bool no_resume = false;
  PipelineOptions pipeline;
  PictureOptions pictures;
  ScanOptions input;
};

// A readable regular file, or an IoError naming it.
void requireReadable(const std::string& path) {
  std::error_code ec;
  if (!stdfs::exists(path, ec)) throw IoError(text::printable(path) + ": no such file");
  if (!stdfs::is_regular_file(path, ec)) throw IoError(text::printable(path) + ": not a regular file");
  if (!std::ifstream(path, std::ios::binary)) throw IoError(text::printable(path) + ": cannot be read");
}

// The sequence as a one-scene dataset: step k is the k-th file given.
store::Scene sequenceScene(const TrackOptions& o) {
  store::Scene scene;
  scene.name = o.name;
  scene.dir = stdfs::path(o.scans.front()).parent_path();
  for (std::size_t k = 0; k < o.scans.size(); ++k) scene.steps.push_back({.k = static_cast<int>(k), .ply = o.scans[k], .equivalences = {}});
  return scene;
}

void runTrack(const TrackOptions& o) {
  if (o.scans.size() < 2)
    throw InvalidArgument("rescan track: give the labelled first scan and at least one later scan");
  if (o.name.empty() || o.name.find_first_of("/\\") != std::string::npos || o.name == "." || o.name == "..")
    throw InvalidArgument("rescan track: --name " + text::quoted(o.name) + " is not a folder name");
  for (const std::string& s : o.scans) requireReadable(s);
  if (!o.classes.empty()) requireReadable(o.classes);
  std::vector<stdfs::path> apart(o.scans.begin(), o.scans.end());
  if (!o.classes.empty()) apart.emplace_back(o.classes);
  store::refuseOutputInInputs(o.out, {.folders = {}, .apart = apart});
  const ClassTable classes = classesOption(o.classes, ClassTable::nyu40());
  const store::Scene scene = sequenceScene(o);
  const store::OutputLock lock(o.out);
  const auto ctx = openDevice();
  pipeline::SceneRunParams p = sceneRunParams(o.pipeline, o.input, !o.no_resume, &o.pictures);
  p.truth_pictures = false;
  if (!globalOptions().quiet)
    p.progress = [](const pipeline::SceneProgress& e) { std::fprintf(stderr, "rescan: %s\n", e.text().c_str()); };
  const pipeline::SceneRunResult r = pipeline::runScene(scene, classes, o.out, ctx.get(), p);

  std::cout << "rescan track: " << o.scans.size() << " scans, " << r.steps.size() << " steps on " << deviceLabel(ctx.get());
  if (r.resumed) std::cout << " (" << r.resumed << " finished before, resumed)";
  std::cout << ", " << fmt3(r.seconds) << " s\n";
  for (const auto& s : r.steps)
    std::cout << "  step " << s.k << " (" << s.scan << "): " << stepSummary(s) << "\n" << changeTable(s, classes);
  std::cout << "  predictions " << r.predictions.string() << "\n  records     " << (r.dir / "steps").string()
            << "\n  model       " << pipeline::sceneModelPath(o.out, r.scene).string() << "\n";
  if (!r.pictures.empty()) std::cout << "  pictures    " << (r.dir / "pictures").string() << ", sheet " << r.pictures.back().string() << "\n";
}

}  // namespace

void addTrackCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "track", "Segment a sequence of your own scans inductively from the labelled first one (any file names)");
  auto o = std::make_shared<TrackOptions>();
  cmd->add_option("scans", o->scans,
                  "The first scan with instance labels (class_idx, instance_idx), then the later scans in order (PLY point clouds)")
      ->required();
  cmd->add_option("--out", o->out, "Output folder: <out>/<name>/{predictions,steps,model,pictures}")->required();
  cmd->add_option("--name", o->name, "Name of the sequence: its folder under --out and the prefix of its files")
      ->capture_default_str();
  addClassesOption(cmd, o->classes);
  cmd->add_flag("--no-resume", o->no_resume, "Start again from the first scan even where finished steps are found");
  addPipelineOptions(cmd, o->pipeline);
  addPictureOptions(cmd, o->pictures);
  addScanOptions(cmd, o->input);
  cmd->callback([o] { runTrack(*o); });
}

}  // namespace rescan::cli
