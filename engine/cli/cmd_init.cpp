// rescan init <t0 scan> --out <model>: the first temporal model from a segmented first scan.
#include <cstdio>
#include <iostream>
#include <sstream>

#include "engine/cli/commands.h"
#include "engine/cli/scan_input.h"
#include "engine/core/error.h"
#include "engine/core/log.h"
#include "engine/points/distinct.h"
#include "engine/store/init_model.h"
#include "engine/store/model_store.h"
#include "engine/store/output_folder.h"

namespace rescan::cli {
namespace {

StaticClassSet parseStaticList(const std::string& text, const ClassTable& classes) {
  StaticClassSet out;
  std::stringstream ss(text);
  std::string tok;
  while (std::getline(ss, tok, ',')) {
    if (tok.empty()) continue;
    try {
      std::size_t used = 0;
      const int id = std::stoi(tok, &used);
      if (used != tok.size()) throw std::invalid_argument(tok);
      out.insert(id);
    } catch (const std::exception&) {
      const auto id = classes.idOf(tok);
      if (!id) throw InvalidArgument("--static: '" + tok + "' is neither a class id nor a class name");
      out.insert(*id);
    }
  }
  return out;
}

struct InitOptions {
  std::string scan, out, classes, static_list;
  ScanOptions input;
  std::size_t min_points = 1;
};

void runInit(const InitOptions& o) {
  // The store replaces the whole --out folder: it may not hold the scan or lie in its dataset.
  store::refuseOutputInInputs(o.out, {.folders = {}, .apart = {o.scan}});
  store::refuseLinksOutOf(o.out);
  const ScanInput in = loadScan(o.scan, o.input);
  store::InitParams params;
  if (!o.classes.empty()) params.classes = ClassTable::load(o.classes);
  if (!o.static_list.empty()) params.static_classes = parseStaticList(o.static_list, params.classes);
  params.min_points = o.min_points;
  if (in.cloud.empty()) throw IoError(o.scan + ": the first scan has no points (an empty vertex element)");
  if (!in.cloud.hasClasses() || !in.cloud.hasInstances())
    throw IoError(o.scan + ": the first scan needs class and instance labels (class_idx and instance_idx properties)");
  // Object geometry from distinct points: piles of coincident points would degenerate later neighbourhoods.
  const store::InitResult r = store::initModel(points::collapseDuplicates(in.cloud).cloud, o.scan, params);
  for (const std::int32_t c : r.unknown_classes)
    log::warn(o.scan, ": class id ", c, " is not in the class table (kept; shown as '", params.classes.name(c), "')");
  store::removeStagingDebrisBeside(o.out);
  store::saveModel(r.model, o.out);

  std::size_t dynamic = 0;
  for (const auto& obj : r.model.objects) dynamic += r.model.isStatic(obj) ? 0 : 1;
  std::printf("model       %s\n", o.out.c_str());
  std::printf("objects     %zu (%zu dynamic, %zu static)\n", r.model.objects.size(), dynamic, r.model.objects.size() - dynamic);
  std::printf("scan        %s, %zu points (%zu without instance)\n", o.scan.c_str(), in.cloud.size(), r.unassigned_points);
  if (r.dropped_instances) std::printf("dropped     %zu instances with fewer than %zu points\n", r.dropped_instances, o.min_points);
  if (r.mixed_class_instances) std::printf("note        %zu instances had mixed classes (majority taken)\n", r.mixed_class_instances);
}

}  // namespace

void addInitCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("init", "Build the temporal model from a segmented first scan (step 0)");
  auto o = std::make_shared<InitOptions>();
  cmd->add_option("scan", o->scan, "Segmented first scan (PLY with class_idx and instance_idx)")->required();
  cmd->add_option("--out", o->out, "Model store folder to write (replaced atomically)")->required();
  addScanOptions(cmd, o->input);
  cmd->add_option("--classes", o->classes, "Class table (nyu40_classes.txt); default NYU40");
  cmd->add_option("--static", o->static_list,
                  "Comma-separated static classes (ids or names); default: unlabelled, wall, floor, cabinet, door, "
                  "window, bookshelf, picture, counter, shelves, ceiling");
  cmd->add_option("--min-points", o->min_points, "Drop instances with fewer points")->capture_default_str();
  cmd->callback([o] { runInit(*o); });
}

}  // namespace rescan::cli
