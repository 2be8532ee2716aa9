// runScene (see scene_run.h): init from the ground truth of step 0, then one runStep per later step, each
// step's prediction, record and model written atomically in that order, so a killed run resumes exactly.
#include "engine/pipeline/scene_run.h"

#include <nlohmann/json.hpp>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <limits>
#include <optional>
#include <system_error>

#include "engine/core/error.h"
#include "engine/core/fs.h"
#include "engine/core/log.h"
#include "engine/eval/changes.h"
#include "engine/io/ply.h"
#include "engine/points/distinct.h"
#include "engine/points/grid_index.h"
#include "engine/points/room_check.h"
#include "engine/points/sampling.h"
#include "engine/store/model_store.h"
#include "engine/pipeline/pictures.h"

namespace rescan::pipeline {

namespace stdfs = std::filesystem;
using nlohmann::json;

stdfs::path scenePredictionPath(const stdfs::path& out, const std::string& scene, int k) {
  return out / scene / "predictions" / (scene + "_" + std::to_string(k) + ".ply");
}
stdfs::path sceneRecordPath(const stdfs::path& out, const std::string& scene, int k) {
  return out / scene / "steps" / (scene + "_" + std::to_string(k) + ".json");
}
stdfs::path sceneModelPath(const stdfs::path& out, const std::string& scene) { return out / scene / "model"; }
stdfs::path sceneSamplesPath(const stdfs::path& out, const std::string& scene, int k) {
  return out / scene / "steps" / (scene + "_" + std::to_string(k) + ".samples.ply");
}


std::string stepRecordJson(const StepRecord& r, const ClassTable& classes) {
  json j;
  j["format"] = "rescan-step";
  j["version"] = 1;
  j["scene"] = r.scene;
  j["k"] = r.k;
  j["scan"] = r.scan;
  j["device"] = r.device;
  j["seconds"] = r.seconds;
  j["points"] = r.points;
  j["static_points"] = r.static_points;
  j["labelled_points"] = r.labelled_points;
  j["kept_points"] = r.kept_points;
  j["objects"] = r.objects;
  j["spacing"] = r.spacing;
  j["stayed"] = r.stayed;
  j["stayed_unseen"] = r.stayed_unseen;
  j["found_again"] = r.found_again;
  j["moves_refused"] = r.moves_refused;
  j["normals_estimated"] = r.normals_estimated;
  j["colour_gain"] = r.colour_gain ? json::array({r.colour_gain->x(), r.colour_gain->y(), r.colour_gain->z()}) : json(nullptr);
  j["oracle_static_mask"] = r.oracle_static_mask;
  j["options"] = r.options;
  const RegistrationRecord& g = r.registration;
  json matrix = json::array();
  const Mat4d m = g.pose.matrix();
  for (int row = 0; row < 4; ++row)
    for (int col = 0; col < 4; ++col) matrix.push_back(m(row, col));
  j["registration"] = {{"enabled", g.enabled},
                       {"applied", g.applied},
                       {"yaw_deg", g.yaw_deg},
                       {"tilt_deg", g.tilt_deg},
                       {"translation", {g.translation.x(), g.translation.y(), g.translation.z()}},
                       {"matrix", matrix},
                       {"static_score", g.static_score},
                       {"full_score", g.full_score},
                       {"candidates", g.candidates}};
  j["frame"] = r.frame;
  j["mesh_vertices"] = r.mesh_vertices;
  json stages = json::array();
  for (const auto& t : r.times) stages.push_back({{"stage", t.stage}, {"seconds", t.seconds}});
  j["stages"] = stages;
  json changes = json::array();
  for (const auto& c : r.changes) {
    json e = {{"uid", c.uid},
              {"class", c.class_id},
              {"class_name", classes.name(c.class_id)},
              {"change", std::string(changeKindName(c.kind))},
              {"distance", c.distance},
              {"yaw_deg", c.yaw_deg}};
    if (c.from) e["from"] = eval::floorPlaceJson(*c.from);
    if (c.to) e["to"] = eval::floorPlaceJson(*c.to);
    if (c.kind == ChangeKind::kAppeared || c.kind == ChangeKind::kSeen) e["seen_before"] = c.seen_before;
    changes.push_back(std::move(e));
  }
  j["changes"] = changes;
  return j.dump(2) + "\n";
}

StepRecord parseStepRecord(const std::string& text, const std::string& path) {
  try {
    const json j = json::parse(text);
    if (j.at("format").get<std::string>() != "rescan-step") throw IoError(path + ": not a rescan-step record");
    StepRecord r;
    r.scene = j.at("scene").get<std::string>();
    r.k = j.at("k").get<int>();
    r.scan = j.at("scan").get<std::string>();
    r.device = j.at("device").get<std::string>();
    r.seconds = j.at("seconds").get<double>();
    r.points = j.at("points").get<std::size_t>();
    r.static_points = j.at("static_points").get<std::size_t>();
    r.labelled_points = j.at("labelled_points").get<std::size_t>();
    r.kept_points = j.at("kept_points").get<std::size_t>();
    r.objects = j.at("objects").get<std::size_t>();
    r.spacing = j.value("spacing", 0.0);  // records before these fields have neither
    r.stayed = j.value("stayed", std::size_t{0});
    r.stayed_unseen = j.value("stayed_unseen", std::size_t{0});
    r.found_again = j.value("found_again", std::size_t{0});
    r.moves_refused = j.value("moves_refused", std::size_t{0});
    r.normals_estimated = j.value("normals_estimated", false);
    if (const auto g = j.find("colour_gain"); g != j.end() && g->is_array())
      r.colour_gain = Vec3f(g->at(0).get<float>(), g->at(1).get<float>(), g->at(2).get<float>());
    r.oracle_static_mask = j.at("oracle_static_mask").get<bool>();
    r.options = j.value("options", std::string());
    if (j.contains("registration")) {  // records before registration have none
      const json& g = j.at("registration");
      RegistrationRecord& rg = r.registration;
      rg.enabled = g.at("enabled").get<bool>();
      rg.applied = g.at("applied").get<bool>();
      rg.yaw_deg = g.at("yaw_deg").get<double>();
      rg.tilt_deg = g.at("tilt_deg").get<double>();
      const auto& t = g.at("translation");
      rg.translation = Vec3d(t.at(0).get<double>(), t.at(1).get<double>(), t.at(2).get<double>());
      const auto& mv = g.at("matrix");
      if (mv.size() != 16) throw IoError(path + ": registration matrix has " + std::to_string(mv.size()) + " numbers, not 16");
      Mat4d m;
      for (int row = 0; row < 4; ++row)
        for (int col = 0; col < 4; ++col) m(row, col) = mv.at(static_cast<std::size_t>(row * 4 + col)).get<double>();
      try {
        rg.pose = Pose::fromMatrix(m);
      } catch (const InvalidArgument& e) {
        throw IoError(path + ": registration matrix: " + e.what());
      }
      rg.static_score = g.at("static_score").get<double>();
      rg.full_score = g.at("full_score").get<double>();
      rg.candidates = g.at("candidates").get<std::size_t>();
    }
    r.frame = j.value("frame", std::string("scan"));
    r.mesh_vertices = j.value("mesh_vertices", false);  // records before mesh predictions have none
    if (r.frame != "scan" && r.frame != "model") throw IoError(path + ": frame '" + r.frame + "' is neither scan nor model");
    for (const auto& s : j.at("stages")) r.times.push_back({s.at("stage").get<std::string>(), s.at("seconds").get<double>()});
    for (const auto& c : j.at("changes")) {
      ObjectChange oc{.uid = c.at("uid").get<std::int32_t>(), .class_id = c.at("class").get<std::int32_t>()};
      const std::string kind = c.at("change").get<std::string>();
      oc.kind = kind == "moved" ? ChangeKind::kMoved
                : kind == "appeared" ? ChangeKind::kAppeared
                : kind == "disappeared" ? ChangeKind::kDisappeared
                : kind == "seen"        ? ChangeKind::kSeen
                : ChangeKind::kUnchanged;
      oc.distance = c.at("distance").get<double>();
      oc.yaw_deg = c.at("yaw_deg").get<double>();
      oc.from = eval::floorPlaceIn(c, "from");
      oc.to = eval::floorPlaceIn(c, "to");
      oc.seen_before = c.value("seen_before", 1.0);
      r.changes.push_back(oc);
    }
    return r;
  } catch (const json::exception& e) {
    throw IoError(path + ": malformed step record: " + e.what());
  }
}

namespace {

bool isFile(const stdfs::path& p) {
  std::error_code ec;
  return stdfs::is_regular_file(p, ec);
}

// A scan of the scene: a point cloud as read, or a mesh's samples at params.mesh_density (the mesh kept
// in `mesh`, whose vertices the prediction is written on); and the label names its predictions get: the
// file's own with input_label_names, else the engine's.
PointCloud readScan(const stdfs::path& path, const SceneRunParams& params, bool require_labels, io::PlyLabelNames& names,
                    std::optional<TriangleMesh>& mesh) {
  io::PlyData d = io::readPly(path.string(), {.frame = params.frame, .require_labels = require_labels});
  names = params.input_label_names ? io::labelNamesOrDefault(d.label_names) : io::PlyLabelNames{};
  mesh.reset();
  if (!d.has_faces()) return std::move(d.mesh.vertices);
  PointCloud samples = sampleScanMesh(d.mesh, params.mesh_density, path.string());
  mesh = std::move(d.mesh);
  return samples;
}

// The last step k such that the model store holds arrangement k and steps 1..k have a prediction and a
// record; 0 when nothing usable is there (start from the ground truth of step 0).
int finishedSteps(const stdfs::path& out, const store::Scene& scene, TemporalModel& model) {
  const stdfs::path dir = sceneModelPath(out, scene.name);
  if (!isFile(dir / "model.json")) return 0;
  try {
    model = store::loadModel(dir);
  } catch (const IoError& e) {
    log::warn(scene.name, ": ignoring an unreadable model store, starting again (", e.what(), ")");
    return 0;
  }
  if (model.arrangements.empty()) return 0;
  const int last = std::min<int>(model.arrangements.back().step, static_cast<int>(scene.steps.size()) - 1);
  if (!isFile(scenePredictionPath(out, scene.name, 0))) return 0;
  for (int k = 1; k <= last; ++k)
    if (!isFile(scenePredictionPath(out, scene.name, k)) || !isFile(sceneRecordPath(out, scene.name, k))) return 0;
  return last;
}

// Pictures of steps 0..last from the written predictions, the scans' ground truth (when labelled) and the
// final model, then the contact sheet; every cloud in the model's frame (`records`: steps 1..last).
std::vector<stdfs::path> writePictures(const store::Scene& scene, const stdfs::path& out, int last,
                                       const TemporalModel& model, const std::vector<StepRecord>& records,
                                       gpu::Context* ctx, const SceneRunParams& params) {
  StepPictureWriter writer(ctx, params.picture_width, params.picture_height, scene.name);
  if (!writer.available()) return {};
  std::vector<stdfs::path> written;
  const stdfs::path dir = out / scene.name / "pictures";
  for (int k = 0; k <= last; ++k) {
    // a mesh scan's prediction and truth on its vertices
    PointCloud pred = io::readVertices(scenePredictionPath(out, scene.name, k).string(), {.frame = params.frame, .require_labels = true});
    PointCloud gt;
    if (params.truth_pictures) gt = io::readVertices(scene.steps[static_cast<std::size_t>(k)].ply.string(), {.frame = params.frame});
    if (k >= 1 && static_cast<std::size_t>(k) <= records.size()) {
      const StepRecord& rec = records[static_cast<std::size_t>(k) - 1];
      pred = predictionInModelFrame(std::move(pred), rec);
      if (rec.registration.applied && !gt.empty()) gt = transformed(gt, rec.registration.pose);  // the scan's file: its own frame
    }
    const bool has_gt = params.truth_pictures && gt.hasClasses() && gt.hasInstances() && gt.size() == pred.size();
    StepPictureSpec spec;
    spec.step = k;
    spec.prediction = &pred;
    spec.ground_truth = has_gt ? &gt : nullptr;
    spec.model = &model;
    spec.caption = k == 0 ? "step 0 (given)" : "step " + std::to_string(k);
    for (auto& p : writer.write(spec, dir, scene.name + "_")) written.push_back(std::move(p));
  }
  const stdfs::path sheet = out / scene.name / (scene.name + "_sheet.png");
  if (writer.writeSheet(sheet, scene.name)) written.push_back(sheet);
  return written;
}

}  // namespace

PointCloud sampleScanMesh(const TriangleMesh& mesh, double density, const std::string& path) {
  // The units first (the reader scaled the vertices): a mesh in millimetres sampled per square metre
  // would make a million times the points.
  const points::RoomCheck room = points::checkRoom(mesh.vertices, {.check_up = false});
  if (!room.ok) throw IoError(path + ": " + room.problem);
  PointCloud samples;
  try {
    samples = points::sampleMesh(mesh, {.density = density});
  } catch (const InvalidArgument& e) {
    throw IoError(path + ": " + e.what());
  }
  log::info(path, ": mesh with ", mesh.faces.size(), " faces sampled to ", samples.size(), " points");
  return samples;
}

StepResult runStepOnDistinctPoints(const StepInput& input, gpu::Context* ctx, const StepParams& params) {
  if (!input.scan) return runStep(input, ctx, params);  // runStep's own error
  const points::DistinctPoints scan = points::collapseDuplicates(*input.scan);
  std::optional<points::DistinctPoints> previous;
  if (input.previous_scan) previous = points::collapseDuplicates(*input.previous_scan);
  if (scan.collapsed)
    log::info(input.scan_name, ": ", scan.collapsed, " coincident points merged (", scan.cloud.size(), " distinct)");
  StepInput in = input;
  in.scan = &scan.cloud;
  if (previous) in.previous_scan = &previous->cloud;
  StepResult r = runStep(in, ctx, params);
  if (scan.collapsed)  // every input point, in the frame the step left its distinct points in
    r.segmented = points::expandLabels(r.registration.applied ? transformed(*input.scan, r.registration.pose) : *input.scan,
                                       r.segmented, scan.of);
  return r;
}

TriangleMesh predictionOf(const StepResult& r, const PointCloud& scan, OutputFrame frame, const TriangleMesh* mesh) {
  TriangleMesh out;
  if (!mesh) {
    out.vertices = segmentedIn(r, scan, frame);
    return out;
  }
  // Labels looked up in the scan's own frame, where the mesh is; then moved as the segmented scan is.
  const PointCloud labelled = segmentedIn(r, scan, OutputFrame::kScan);
  if (labelled.empty()) throw InvalidArgument("pipeline::predictionOf: no segmented points to label the mesh's vertices from");
  out = *mesh;
  PointCloud& v = out.vertices;
  v.class_id.assign(v.size(), 0);
  v.instance_id.assign(v.size(), kNoInstance);
  const points::GridIndex index(labelled.positions, 0.02f);  // about two sample spacings at 10000 points per m^2
  const float inf = std::numeric_limits<float>::infinity();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, v.size(), 4096), [&](const tbb::blocked_range<std::size_t>& b) {
    points::Neighbor nb;
    for (std::size_t i = b.begin(); i != b.end(); ++i) {
      if (!index.nearest(v.positions[i], inf, nb)) continue;
      if (labelled.hasClasses()) v.class_id[i] = labelled.class_id[nb.index];
      if (labelled.hasInstances()) v.instance_id[i] = labelled.instance_id[nb.index];
    }
  });
  if (frame == OutputFrame::kModel && r.registration.applied) out.vertices = transformed(out.vertices, r.registration.pose);
  return out;
}

void writePrediction(const stdfs::path& path, const StepResult& r, const PointCloud& scan, OutputFrame frame,
                     const PredictionTarget& target, const io::ScanFrame& file_frame) {
  const TriangleMesh prediction = predictionOf(r, scan, frame, target.mesh);
  const io::PlyWriteParams wp{.frame = file_frame, .label_names = target.label_names};
  if (target.mesh) io::writePly(path.string(), prediction, wp);
  else io::writePly(path.string(), prediction.vertices, wp);
}

PointCloud predictionInModelFrame(PointCloud prediction, const StepRecord& record) {
  if (record.frame == "scan" && record.registration.applied) return transformed(prediction, record.registration.pose);
  return prediction;
}

StepRecord makeStepRecord(const StepResult& r, const std::string& scene, int k, const std::string& scan,
                          std::size_t points, OutputFrame frame) {
  StepRecord rec;
  rec.scene = scene;
  rec.k = k;
  rec.scan = scan;
  rec.device = r.device;
  rec.seconds = r.seconds;
  rec.times = r.times;
  rec.changes = r.changes;
  rec.points = points;
  rec.static_points = r.static_points;
  rec.labelled_points = r.labelled_points;
  rec.kept_points = r.kept_points;
  rec.objects = r.model.objects.size();
  rec.spacing = r.spacing;
  rec.stayed = r.stayed.size();
  rec.stayed_unseen = static_cast<std::size_t>(std::count_if(r.stayed.begin(), r.stayed.end(), [](const arrange::StayDecision& d) { return d.unseen; }));
  rec.found_again = r.reidentified.size();
  rec.moves_refused = r.moves_refused.size();
  rec.normals_estimated = r.normals_estimated;
  if (r.colour_gain.estimated) rec.colour_gain = r.colour_gain.gain;
  rec.oracle_static_mask = r.oracle_static_mask;
  const registration::Registration& g = r.registration;
  rec.registration = {.enabled = r.registration_enabled,
                      .applied = g.applied,
                      .pose = g.pose,
                      .yaw_deg = g.yaw_deg,
                      .tilt_deg = g.tilt_deg,
                      .translation = g.translation,
                      .static_score = g.static_score,
                      .full_score = g.full_score,
                      .candidates = g.candidates};
  rec.frame = std::string(outputFrameName(frame));
  return rec;
}

SceneRunResult runScene(const store::Scene& scene, const ClassTable& classes, const stdfs::path& out,
                        gpu::Context* ctx, const SceneRunParams& params) {
  const auto t0 = std::chrono::steady_clock::now();
  if (scene.steps.empty()) throw IoError(scene.dir.string() + ": scene has no steps");
  SceneRunResult result;
  result.scene = scene.name;
  result.dir = out / scene.name;
  result.predictions = result.dir / "predictions";
  const int steps = static_cast<int>(scene.steps.size());
  auto say = [&](int k, std::string stage) {
    if (params.progress) params.progress({scene.name, k, steps - 1, std::move(stage)});
  };

  TemporalModel model;
  int done = params.resume ? finishedSteps(out, scene, model) : 0;
  PointCloud previous;
  if (done > 0) {
    for (int k = 1; k <= done; ++k) {
      const stdfs::path rp = sceneRecordPath(out, scene.name, k);
      StepRecord rec = parseStepRecord(fs::readFile(rp), rp.string());
      if (rec.options != params.options)
        throw IoError(rp.string() + ": this finished step was computed with the options '" + rec.options +
                      "', this run has '" + params.options + "'; resume with the same options, or use --no-resume or "
                      "another output folder");
      result.steps.push_back(std::move(rec));
    }
    result.resumed = static_cast<std::size_t>(done);
    if (result.steps.back().mesh_vertices) {  // the segmented samples, not the mesh's vertices
      previous = io::readPointCloud(sceneSamplesPath(out, scene.name, done).string(), {.require_labels = true});
    } else {
      previous = io::readPointCloud(scenePredictionPath(out, scene.name, done).string(),
                                    {.frame = params.frame, .require_labels = true});
      previous = predictionInModelFrame(std::move(previous), result.steps.back());
    }
    say(done, "resumed");
  } else {
    say(0, "init");
    io::PlyLabelNames names;
    std::optional<TriangleMesh> mesh0;
    previous = readScan(scene.steps[0].ply, params, /*require_labels=*/true, names, mesh0);
    if (previous.empty()) throw IoError(scene.steps[0].ply.string() + ": the first scan has no points (an empty vertex element)");
    points::requireRoom(previous, scene.steps[0].ply.string());
    store::InitParams ip = params.init;
    ip.classes = classes;
    store::InitResult init = store::initModel(points::collapseDuplicates(previous).cloud, scene.steps[0].ply.string(), ip);
    for (const std::int32_t c : init.unknown_classes)
      log::warn(scene.steps[0].ply.string(), ": class id ", c, " is not in the class table (kept; shown as '",
                classes.name(c), "')");
    model = std::move(init.model);
    const io::PlyWriteParams wp{.frame = params.frame, .label_names = names};
    if (mesh0) io::writePly(scenePredictionPath(out, scene.name, 0).string(), *mesh0, wp);  // the given labels on its vertices
    else io::writePly(scenePredictionPath(out, scene.name, 0).string(), previous, wp);
    store::saveModel(model, sceneModelPath(out, scene.name));
  }

  const int last = params.until_step >= 0 ? std::min(params.until_step, steps - 1) : steps - 1;
  for (int k = done + 1; k <= last; ++k) {
    PredictionTarget target;
    std::optional<TriangleMesh> mesh;
    const PointCloud scan = readScan(scene.steps[static_cast<std::size_t>(k)].ply, params, /*require_labels=*/false, target.label_names, mesh);
    if (mesh) target.mesh = &*mesh;
    points::requireRoom(scan, scene.steps[static_cast<std::size_t>(k)].ply.string());  // before any grid
    StepInput in;
    in.model = &model;
    in.scan = &scan;
    in.previous_scan = &previous;
    in.scan_name = scene.steps[static_cast<std::size_t>(k)].ply.string();
    in.on_stage = [&](std::string_view stage) { say(k, std::string(stage)); };
    StepResult r = runStepOnDistinctPoints(in, ctx, params.step);

    StepRecord rec = makeStepRecord(r, scene.name, k, in.scan_name, scan.size(), params.output_frame);
    rec.options = params.options;
    rec.mesh_vertices = mesh.has_value();

    writePrediction(scenePredictionPath(out, scene.name, k), r, scan, params.output_frame, target, params.frame);
    if (mesh) io::writePly(sceneSamplesPath(out, scene.name, k).string(), r.segmented);  // before the record: a resume needs both
    fs::writeFileAtomic(sceneRecordPath(out, scene.name, k), stepRecordJson(rec, classes));
    store::saveModel(r.model, sceneModelPath(out, scene.name));
    result.steps.push_back(std::move(rec));
    model = std::move(r.model);
    previous = std::move(r.segmented);
  }
  if (params.pictures) {
    say(last, "pictures");
    result.pictures = writePictures(scene, out, last, model, result.steps, ctx, params);
  }
  say(last, "done");
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

}  // namespace rescan::pipeline
