// rescan info <ply>: what a PLY file holds (elements, properties, bounds, classes and instances).
#include <cstdio>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "engine/cli/commands.h"
#include "engine/cli/scan_input.h"
#include "engine/core/class_table.h"
#include "engine/core/text.h"
#include "engine/io/ply.h"

namespace rescan::cli {
namespace {

struct LabelStats {
  std::size_t points = 0;
  Aabb box;
  std::map<std::int32_t, std::size_t> classes;  // for instances: class votes; for classes: instance count via set
};

nlohmann::json vec(const Vec3f& v) { return {v.x(), v.y(), v.z()}; }

void runInfo(const std::string& path, bool json, const ScanOptions& scan, const std::string& classes_file) {
  // info describes any file: a scan that does not look like a room is shown, with the problem noted.
  const ScanInput in = loadScan(path, scan, 10000.0, /*check_room=*/false);
  const PointCloud& c = in.cloud;
  const ClassTable classes = classes_file.empty() ? ClassTable::nyu40() : ClassTable::load(classes_file);
  const Aabb b = bounds(c);

  std::map<std::int32_t, LabelStats> by_class, by_instance;
  std::size_t unlabelled_instance = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const std::int32_t cls = c.hasClasses() ? c.class_id[i] : 0;
    if (c.hasClasses()) {
      auto& s = by_class[cls];
      ++s.points;
      s.box.extend(c.positions[i]);
      if (c.hasInstances() && c.instance_id[i] != kNoInstance) s.classes[c.instance_id[i]] = 1;
    }
    if (c.hasInstances()) {
      if (c.instance_id[i] == kNoInstance) {
        ++unlabelled_instance;
        continue;
      }
      auto& s = by_instance[c.instance_id[i]];
      ++s.points;
      s.box.extend(c.positions[i]);
      ++s.classes[cls];
    }
  }
  auto majority = [](const LabelStats& s) {
    std::int32_t best = 0;
    std::size_t n = 0;
    for (auto [k, v] : s.classes)
      if (v > n) best = k, n = v;
    return best;
  };

  if (json) {
    nlohmann::json j;
    j["file"] = path;
    j["format"] = io::formatName(in.header.format);
    for (const auto& e : in.header.elements) {
      nlohmann::json je{{"name", e.name}, {"count", e.count}};
      for (const auto& p : e.properties) je["properties"].push_back(p.is_list ? "list " + p.count_type + " " + p.type + " " + p.name : p.type + " " + p.name);
      j["elements"].push_back(je);
    }
    j["points"] = c.size();
    j["sampled_from_mesh"] = in.sampled_from_mesh;
    j["attributes"] = {{"normals", c.hasNormals()}, {"colors", c.hasColors()}, {"radius", c.hasRadius()},
                       {"classes", c.hasClasses()}, {"instances", c.hasInstances()}};
    if (!b.empty()) j["bounds"] = {{"min", vec(b.min)}, {"max", vec(b.max)}, {"size", vec(b.size())}};
    for (const auto& [cls, s] : by_class)
      j["classes"].push_back({{"id", cls}, {"name", classes.name(cls)}, {"points", s.points}, {"instances", s.classes.size()}});
    for (const auto& [inst, s] : by_instance)
      j["instances"].push_back({{"id", inst}, {"class", majority(s)}, {"class_name", classes.name(majority(s))},
                                {"points", s.points}, {"center", vec(s.box.center())}, {"size", vec(s.box.size())}});
    j["points_without_instance"] = unlabelled_instance;
    if (!in.room_problem.empty()) j["room_problem"] = in.room_problem;
    std::cout << j.dump(2) << "\n";
    return;
  }

  std::ostringstream os;
  char buf[256];
  os << "file        " << text::printable(path) << "\n";
  os << "format      " << io::formatName(in.header.format) << (in.sampled_from_mesh ? " (mesh, sampled to points)" : "") << "\n";
  for (const auto& e : in.header.elements) {
    os << "element     " << text::printable(e.name) << " " << e.count << ":";
    for (const auto& p : e.properties) os << " " << text::printable(p.name);
    os << "\n";
  }
  os << "points      " << c.size() << (c.empty() ? " (empty)" : "") << "\n";
  os << "attributes  " << (c.hasNormals() ? "normals " : "") << (c.hasColors() ? "colors " : "")
     << (c.hasRadius() ? "radius " : "") << (c.hasClasses() ? "classes " : "") << (c.hasInstances() ? "instances" : "") << "\n";
  if (!b.empty()) {
    std::snprintf(buf, sizeof buf, "bounds      min (%.3f, %.3f, %.3f)  max (%.3f, %.3f, %.3f)  size %.2f x %.2f x %.2f m\n",
                  b.min.x(), b.min.y(), b.min.z(), b.max.x(), b.max.y(), b.max.z(), b.size().x(), b.size().y(), b.size().z());
    os << buf;
  }
  if (!in.room_problem.empty()) os << "problem     " << in.room_problem << "\n";
  if (!by_class.empty()) {
    os << "\nclasses (" << by_class.size() << ")\n";
    std::snprintf(buf, sizeof buf, "  %4s  %-16s %10s %10s\n", "id", "name", "points", "instances");
    os << buf;
    for (const auto& [cls, s] : by_class) {
      std::snprintf(buf, sizeof buf, "  %4d  %-16s %10zu %10zu\n", cls, classes.name(cls).c_str(), s.points, s.classes.size());
      os << buf;
    }
  }
  if (!by_instance.empty()) {
    os << "\ninstances (" << by_instance.size() << ", " << unlabelled_instance << " points without instance)\n";
    std::snprintf(buf, sizeof buf, "  %5s  %-16s %10s   %-24s %s\n", "id", "class", "points", "centre (m)", "size (m)");
    os << buf;
    for (const auto& [inst, s] : by_instance) {
      const Vec3f ce = s.box.center(), sz = s.box.size();
      std::snprintf(buf, sizeof buf, "  %5d  %-16s %10zu   (%6.2f, %5.2f, %6.2f)   %.2f x %.2f x %.2f\n", inst,
                    classes.name(majority(s)).c_str(), s.points, ce.x(), ce.y(), ce.z(), sz.x(), sz.y(), sz.z());
      os << buf;
    }
  }
  std::cout << os.str();
}

}  // namespace

void addInfoCommand(CLI::App& app) {
  auto* cmd = app.add_subcommand("info", "Describe a PLY file: elements, properties, bounds, classes and instances");
  auto path = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  auto scan = std::make_shared<ScanOptions>();
  auto classes = std::make_shared<std::string>();
  cmd->add_option("ply", *path, "PLY file (point cloud or mesh)")->required();
  cmd->add_flag("--json", *json, "Print JSON instead of a table");
  addScanOptions(cmd, *scan);
  cmd->add_option("--classes", *classes, "Class table (nyu40_classes.txt); default NYU40");
  cmd->callback([=] { runInfo(*path, *json, *scan, *classes); });
}

}  // namespace rescan::cli
