// Presets and dataset output.
#include "engine/synth/dataset_writer.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <numbers>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "engine/core/class_table.h"
#include "engine/core/error.h"
#include "engine/core/fs.h"
#include "engine/core/log.h"
#include "engine/core/random.h"
#include "engine/io/ply.h"
#include "engine/points/spacing.h"

namespace rescan::synth {
namespace {

constexpr int kPaperSteps[13] = {3, 4, 3, 5, 3, 3, 4, 3, 5, 3, 3, 3, 3};  // 45 scans

nlohmann::json poseJson(const Pose& p) {
  nlohmann::json a = nlohmann::json::array();
  const Mat4d m = p.matrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) a.push_back(m(r, c));
  return a;
}

nlohmann::json vec3(const Vec3f& v) { return {v.x(), v.y(), v.z()}; }

}  // namespace

Preset parsePreset(const std::string& name) {
  if (name == "tiny") return Preset::kTiny;
  if (name == "paper") return Preset::kPaper;
  if (name == "large") return Preset::kLarge;
  if (name == "cluttered") return Preset::kCluttered;
  if (name == "cluttered-long") return Preset::kClutteredLong;
  throw InvalidArgument("unknown preset '" + name + "' (expected tiny, paper, large, cluttered or cluttered-long)");
}

const char* presetName(Preset p) {
  switch (p) {
    case Preset::kTiny: return "tiny";
    case Preset::kPaper: return "paper";
    case Preset::kLarge: return "large";
    case Preset::kCluttered: return "cluttered";
    case Preset::kClutteredLong: return "cluttered-long";
  }
  return "?";
}

int presetSceneCount(Preset p) {
  switch (p) {
    case Preset::kTiny: return 1;
    case Preset::kPaper: return 13;
    case Preset::kLarge: return 2;
    case Preset::kCluttered: return 8;
    case Preset::kClutteredLong: return 3;
  }
  return 1;
}

int presetSteps(Preset p, int index) {
  if (p == Preset::kTiny) return 3;
  if (p == Preset::kLarge || p == Preset::kCluttered) return 4;
  if (p == Preset::kClutteredLong) return 10;
  return kPaperSteps[static_cast<std::size_t>(index) % 13];
}


namespace {

// Rooms like real annotated rescans: a mix of zones (sleeping, working, eating, washing) in one room, so
// every room has 20 or more classes, props on every support and unannotated clutter.
SceneParams clutteredSceneParams(int index, int steps) {
  SceneParams s;
  s.steps = steps;
  RoomParams& r = s.room;
  MotionParams& m = s.motion;
  r.min_width = r.min_depth = 4.5f;
  r.max_width = r.max_depth = 7.5f;
  r.min_surface = 102.f;  // floor + walls, m²: about 75-115 k points a full capture at 2.5 cm (a rescan
  r.max_surface = 110.f;  // misses some, and a region is left out of a capture over 100 k)
  r.min_height = 2.5f;
  r.max_height = 3.2f;
  r.l_shape_probability = 0.3f;
  r.l_shape_max = 0.4f;
  r.doors = {1, 2};
  r.windows = {1, 2};
  r.pictures = {1, 3};
  r.dining_sets = {0, 1};
  r.dining_chairs = {3, 6};
  r.beds = {0, 0};
  r.lounges = {0, 1};
  r.desks = {1, 2};
  r.cabinets = {2, 3};
  r.bookshelves = {0, 1};
  r.counters = {0, 1};
  r.boxes = {1, 3};
  r.others = {1, 2};
  r.floor_lamps = {0, 1};
  r.fittings = {2, 3};
  r.shelves = {1, 2};
  r.televisions = {0, 1};
  r.whiteboards = {0, 1};
  r.props_per_support = {1, 6};
  r.floor_props = {3, 6};
  r.objects = {50, 58};          // a rescan misses some: 41-62 a scan
  r.small_prop_share = 0.15f;    // with pictures and hidden furniture, 15-40 % of the objects under 300 points
  r.small_prop_area = 0.45f;
  r.class_budget = 23;           // a new object may add one more: 13-24 a scan
  r.clutter = {4, 6};            // about 1-3 % of the points; the scan tops it up to 4-5 %
  r.clutter_on_support = 0.5f;
  switch (index % 5) {
    case 0:  // bedroom with a desk and a wash corner
      r.beds = {1, 1};
      r.desks = {1, 1};
      break;
    case 1:  // living room with a kitchen
      r.lounges = {1, 1};
      r.dining_sets = {1, 1};
      r.counters = {1, 1};
      r.televisions = {1, 1};
      break;
    case 2:  // office
      r.desks = {2, 3};
      r.whiteboards = {1, 1};
      r.bookshelves = {1, 1};
      break;
    case 3:  // studio: bed, sofa, table
      r.beds = {1, 1};
      r.lounges = {1, 1};
      r.desks = {0, 1};
      break;
    default:  // lab / classroom
      r.desks = {2, 3};
      r.dining_sets = {1, 1};
      r.whiteboards = {1, 1};
      break;
  }
  m.moves = {1, 8};
  m.swaps = {0, 2};
  m.removals = {0, 2};
  m.additions = {0, 2};
  m.remove_unloaded = true;
  m.min_distance = 0.3f;
  m.max_distance = 2.0f;
  m.carrier_move_probability = 0.6f;
  m.swap_similar = true;
  return s;
}

}  // namespace

SceneParams presetSceneParams(Preset p, int index) {
  if (p == Preset::kCluttered || p == Preset::kClutteredLong) return clutteredSceneParams(index, presetSteps(p, index));
  SceneParams s;
  s.steps = presetSteps(p, index);
  RoomParams& r = s.room;
  MotionParams& m = s.motion;
  auto none = [&] {
    r.dining_sets = r.beds = r.lounges = r.desks = r.cabinets = r.bookshelves = r.counters = {0, 0};
    r.boxes = r.others = r.floor_lamps = {0, 0};
  };
  none();
  if (p == Preset::kTiny) {
    r.min_width = r.min_depth = 3.8f;
    r.max_width = r.max_depth = 4.4f;
    r.max_height = 2.6f;
    r.doors = {1, 1};
    r.windows = {1, 1};
    r.pictures = {0, 1};
    r.dining_sets = {1, 1};
    r.dining_chairs = {4, 4};
    r.desks = {1, 1};
    r.bookshelves = {1, 1};
    r.cabinets = {0, 1};
    r.boxes = {1, 2};
    r.others = {0, 1};
    m.moves = {1, 2};
    m.swaps = {1, 1};
    m.removals = {0, 1};
    m.additions = {0, 1};
    return s;
  }
  if (p == Preset::kLarge) {
    r.min_width = r.min_depth = 8.f;
    r.max_width = r.max_depth = 10.f;
    r.max_height = 3.f;
    r.doors = {2, 2};
    r.windows = {2, 4};
    r.pictures = {1, 3};
    r.dining_sets = {2, 2};
    r.dining_chairs = {4, 6};
    r.beds = {0, 1};
    r.lounges = {1, 2};
    r.desks = {5, 8};
    r.bookshelves = {2, 3};
    r.cabinets = {1, 3};
    r.counters = {0, 1};
    r.boxes = {3, 5};
    r.others = {2, 3};
    r.floor_lamps = {1, 2};
    m.moves = {2, 5};
    m.swaps = {1, 2};
    m.removals = {0, 2};
    m.additions = {0, 2};
    return s;
  }
  // paper: 13 rooms like the paper's (offices, living rooms, bedrooms, kitchens, studies), 3.5-8 m
  r.min_width = r.min_depth = 3.5f;
  r.max_width = r.max_depth = 7.5f;
  r.doors = {1, 2};
  r.windows = {0, 2};
  r.pictures = {0, 2};
  m.moves = {1, 3};
  m.swaps = {0, 1};
  m.removals = {0, 1};
  m.additions = {0, 1};
  switch (index % 5) {
    case 0:  // bedroom
      r.beds = {1, 1};
      r.desks = {0, 1};
      r.cabinets = {0, 1};
      r.bookshelves = {0, 1};
      r.boxes = {1, 2};
      r.others = {0, 1};
      r.floor_lamps = {0, 1};
      break;
    case 1:  // living room
      r.lounges = {1, 1};
      r.dining_sets = {0, 1};
      r.dining_chairs = {2, 4};
      r.bookshelves = {0, 1};
      r.cabinets = {0, 1};
      r.boxes = {0, 2};
      r.others = {1, 2};
      r.floor_lamps = {0, 1};
      break;
    case 2:  // office
      r.min_width = 4.5f;
      r.desks = {2, 4};
      r.dining_sets = {0, 1};
      r.dining_chairs = {4, 6};
      r.bookshelves = {1, 2};
      r.cabinets = {0, 2};
      r.boxes = {1, 3};
      break;
    case 3:  // kitchen with a dining table
      r.counters = {1, 2};
      r.dining_sets = {1, 1};
      r.dining_chairs = {4, 6};
      r.cabinets = {0, 1};
      r.boxes = {0, 2};
      r.others = {0, 1};
      break;
    default:  // study / lab
      r.desks = {1, 2};
      r.lounges = {0, 1};
      r.bookshelves = {1, 2};
      r.boxes = {1, 3};
      r.others = {0, 2};
      break;
  }
  return s;
}

ScanParams presetScanParams(Preset p) {
  ScanParams s;
  if (p == Preset::kTiny) {
    s.camera.width = 320;
    s.camera.height = 240;
    s.path.min_frames = 30;
    s.path.max_frames = 60;
    s.spacing = 0.02f;
    s.fusion_voxel = 0.014f;
    return s;
  }
  if (p == Preset::kCluttered || p == Preset::kClutteredLong) {
    // mesh-vertex density (2.5 cm) from a coarser camera; partial, noisy, re-coloured rescans
    s.camera.width = 384;
    s.camera.height = 288;
    s.path.min_frames = 90;  // small rooms too are walked slowly enough to see most surfaces
    s.path.max_frames = 140;
    s.spacing = 0.025f;
    s.fusion_voxel = 0.012f;
    s.variation.noise_min = 0.003f;
    s.variation.noise_max = 0.005f;
    s.variation.color_gain = 0.04f;
    s.variation.missing_min = 0.05f;
    s.variation.missing_max = 0.15f;
    s.variation.points_min = 72000;
    s.variation.points_max = 100000;
    s.variation.unannotated_min = 0.042f;
    s.variation.unannotated_max = 0.048f;
    return s;
  }
  // a full-room walk takes 40-140 frames: 512 x 384 pixels keep it fast and still sample every surface
  // within range finer than the fused 7 mm voxels
  s.camera.width = 512;
  s.camera.height = 384;
  s.path.min_frames = 40;
  s.path.max_frames = p == Preset::kLarge ? 240 : 140;
  return s;
}

ScanParams scanParamsWithSpacing(Preset preset, float spacing) {
  if (!(spacing > 0.f)) throw InvalidArgument("scanParamsWithSpacing: spacing must be > 0");
  ScanParams s = presetScanParams(preset);
  if (spacing < s.spacing) s.fusion_voxel = std::min(s.fusion_voxel, 0.7f * spacing);
  s.variation.points_min = points::countAtSpacing(s.variation.points_min, s.spacing, spacing);
  s.variation.points_max = points::countAtSpacing(s.variation.points_max, s.spacing, spacing);
  s.spacing = spacing;
  return s;
}

std::string sceneName(Preset preset, int index) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "synth_%s_%03d", presetName(preset), index);
  return buf;
}

std::string equivalenceText(const SyntheticScene& scene, int k) {
  std::ostringstream os;
  for (const auto& [base, eq] : equivalentInstances(scene, k)) {
    os << base << " |";
    for (std::int32_t e : eq) os << ' ' << e;
    os << '\n';
  }
  return os.str();
}

std::string classListText() {
  std::ostringstream os;
  const ClassTable table = ClassTable::nyu40();  // named: entries() of a temporary would dangle
  for (const auto& c : table.entries()) os << "class " << c.name << ' ' << c.id << '\n';
  return os.str();
}

std::string truthJson(const SyntheticScene& scene, const std::string& preset, std::uint64_t dataset_seed, const std::vector<std::size_t>& points) {
  nlohmann::json j;
  j["format"] = "rescan-truth";
  j["version"] = 1;
  j["scene"] = scene.name;
  j["seed"] = dataset_seed;
  j["scene_seed"] = scene.seed;
  j["preset"] = preset;
  j["room"] = {{"width", scene.room.width}, {"depth", scene.room.depth}, {"height", scene.room.height}, {"wall_thickness", scene.room.wall_thickness}};
  nlohmann::json templates = nlohmann::json::array();
  for (const auto& t : scene.templates)
    templates.push_back({{"name", t.name}, {"class", t.class_id}, {"static", t.is_static}, {"bounds", {{"min", vec3(t.bounds.min)}, {"max", vec3(t.bounds.max)}}}});
  j["templates"] = templates;
  nlohmann::json steps = nlohmann::json::array();
  for (std::size_t k = 0; k < scene.steps.size(); ++k) {
    const Step& s = scene.steps[k];
    nlohmann::json js;
    js["k"] = k;
    if (k < points.size()) js["points"] = points[k];
    nlohmann::json objects = nlohmann::json::array();
    for (const auto& o : s.objects) {
      const Template& t = scene.templates[static_cast<std::size_t>(o.template_index)];
      nlohmann::json jo{{"instance", o.instance}, {"class", t.class_id}, {"template", t.name}, {"static", t.is_static || isRoomStructure(t)},
                        {"pose", poseJson(o.pose)}};
      if (o.carrier != kNoInstance) jo["carrier"] = o.carrier;
      objects.push_back(jo);
    }
    js["objects"] = objects;
    nlohmann::json changes = nlohmann::json::array();
    for (const auto& c : s.changes) {
      nlohmann::json jc{{"instance", c.instance}, {"type", changeName(c.type)}};
      if (c.type == ChangeType::kSwapped) jc["with"] = c.other;
      if (c.type == ChangeType::kCarried) jc["on"] = c.other;
      if (c.type == ChangeType::kMoved || c.type == ChangeType::kSwapped || c.type == ChangeType::kCarried) {
        jc["distance"] = c.distance;
        jc["yaw_deg"] = c.yaw_deg;
      }
      changes.push_back(jc);
    }
    js["changes"] = changes;
    js["changed_since_0"] = s.changed_since_0;
    steps.push_back(js);
  }
  j["steps"] = steps;
  return j.dump(1) + "\n";
}

FileLayout parseLayout(const std::string& name) {
  if (name == "rescan") return FileLayout::kRescan;
  if (name == "scannet") return FileLayout::kScanNet;
  if (name == "3rscan") return FileLayout::k3RScan;
  throw InvalidArgument("unknown layout '" + name + "' (rescan, scannet or 3rscan)");
}

Pose captureOffset(std::uint64_t dataset_seed, int scene, int k) {
  if (k <= 0) return Pose::identity();
  Rng r(hashIndex(hashIndex(dataset_seed, static_cast<std::uint64_t>(scene)), 0xCA97u + static_cast<std::uint64_t>(k)));
  const double yaw = r.uniform(-std::numbers::pi, std::numbers::pi), x = r.uniform(-1.0, 1.0), z = r.uniform(-1.0, 1.0);
  return Pose::floor(x, z, yaw);
}

namespace {

// Scan k of scene s as an own-scan layout writes it: its path under `out`, then the file (see FileLayout).
std::filesystem::path ownScanPath(const DatasetParams& params, const std::string& scene, int s, std::size_t k) {
  if (params.layout == FileLayout::kScanNet) {
    char name[32];
    std::snprintf(name, sizeof name, "scene%04d_%02zu", s, k);
    return params.out / name / (std::string(name) + "_vh_clean_2.labels.ply");
  }
  return params.out / scene / ("scan_" + std::to_string(k)) / "labels.instances.annotated.v2.ply";
}

void writeOwnScan(const std::filesystem::path& path, const PointCloud& scan, const Pose& capture, FileLayout layout) {
  PointCloud c = transformed(scan, capture);
  c.normals.clear();
  c.radius.clear();
  for (auto& id : c.instance_id)  // objectId: 0 = none, so every instance one up
    if (id != kNoInstance) ++id;
  io::PlyWriteParams w;
  w.frame.z_up = true;
  w.reference_layout = false;
  w.label_names = {layout == FileLayout::kScanNet ? "label" : "NYU40", "objectId"};
  io::writePly(path.string(), c, w);
}

}  // namespace

DatasetSummary writeDataset(const DatasetParams& params) {
  if (params.out.empty()) throw InvalidArgument("writeDataset: no output folder");
  if (params.scenes < 0) throw InvalidArgument("writeDataset: scenes must be >= 0");
  if (params.steps != 0 && (params.steps < 2 || params.steps > 12))
    throw InvalidArgument("writeDataset: steps must be 2..12 (or 0 for the preset's), got " + std::to_string(params.steps));
  if (params.spacing != 0.f && !(params.spacing >= 0.002f && params.spacing <= 0.2f))
    throw InvalidArgument("writeDataset: spacing must be 0.002..0.2 m (or 0 for the preset's), got " + std::to_string(params.spacing));
  const auto t0 = std::chrono::steady_clock::now();
  const int n = params.scenes > 0 ? params.scenes : presetSceneCount(params.preset);
  const ScanParams scan = params.spacing > 0.f ? scanParamsWithSpacing(params.preset, params.spacing) : presetScanParams(params.preset);
  DatasetSummary sum;
  sum.root = params.out;
  std::string list;
  for (int s = 0; s < n; ++s) {
    const std::string name = sceneName(params.preset, s);
    const std::uint64_t scene_seed = hashIndex(params.seed, static_cast<std::uint64_t>(s));
    SceneParams sp = presetSceneParams(params.preset, s);
    if (params.steps > 0) sp.steps = params.steps;
    if (params.still) sp.motion.moves = sp.motion.swaps = sp.motion.removals = sp.motion.additions = {0, 0};
    const SyntheticScene scene = generateScene(sp, scene_seed, name);
    const auto dir = params.out / name;
    SceneSummary ss;
    ss.name = name;
    ss.steps = static_cast<int>(scene.steps.size());
    std::set<std::int32_t> ids;
    for (std::size_t k = 0; k < scene.steps.size(); ++k) {
      const auto tk = std::chrono::steady_clock::now();
      const ScanResult r = scanScene(scene, static_cast<int>(k), scan, scene_seed);
      const std::string base = name + "_" + std::to_string(k);
      if (params.layout == FileLayout::kRescan) {
        io::writePly((dir / "gt_segmentation" / (base + ".ply")).string(), r.cloud);
        fs::writeFileAtomic(dir / "gt_segmentation" / (base + ".txt"), equivalenceText(scene, static_cast<int>(k)));
      } else {
        writeOwnScan(ownScanPath(params, name, s, k), r.cloud, captureOffset(params.seed, s, static_cast<int>(k)), params.layout);
      }
      ss.points.push_back(r.cloud.size());
      ss.changes += scene.steps[k].changes.size();
      for (const auto& o : scene.steps[k].objects) ids.insert(o.instance);
      const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - tk).count();
      std::ostringstream msg;
      msg << "synth: " << base << ": " << r.cloud.size() << " points, " << scene.steps[k].objects.size() << " objects, "
          << r.path.size() << " frames (" << static_cast<int>(secs * 1000) << " ms)";
      log::info(msg.str());
      if (params.progress) params.progress(msg.str());
    }
    ss.objects = ids.size();
    if (params.layout == FileLayout::kRescan)
      fs::writeFileAtomic(dir / "truth.json", truthJson(scene, presetName(params.preset), params.seed, ss.points));
    sum.scans += ss.points.size();
    for (std::size_t p : ss.points) sum.points += p;
    sum.objects += ss.objects;
    sum.changes += ss.changes;
    sum.scenes.push_back(std::move(ss));
    list += name + "\n";
  }
  fs::writeFileAtomic(params.out / "nyu40_classes.txt", classListText());
  if (params.layout == FileLayout::kRescan) fs::writeFileAtomic(params.out / "scene_list.txt", list);
  sum.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return sum;
}

}  // namespace rescan::synth
