// End to end on the tiny synthetic preset: every step predicted, the metrics at least the no-motion
// baseline's (whole scan) and far above it on moved objects, uids kept, what the truth removes reported
// disappeared, and a run interrupted after a step and resumed writes the same files as an uninterrupted one.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <limits>

#include "engine/arrange/placements.h"
#include "engine/core/fs.h"
#include "engine/core/random.h"
#include "engine/eval/baseline.h"
#include "engine/eval/changes.h"
#include "engine/eval/evaluate.h"
#include "engine/io/ply.h"
#include "engine/pipeline/scene_run.h"
#include "engine/store/dataset.h"
#include "engine/store/model_store.h"
#include "engine/synth/dataset_writer.h"
#include "engine/synth/scene.h"
#include "tests/support/fixtures.h"

namespace rescan::pipeline {
namespace {

namespace stdfs = std::filesystem;

struct Shared {
  stdfs::path root, out;
  store::Dataset ds;
  SceneRunResult run;
};

Shared& shared() {
  static Shared s = [] {
    Shared x;
    const stdfs::path dir = fixtures::sharedDir("scene_run_shared");
    x.root = dir / "data";
    x.out = dir / "out";
    synth::writeDataset({.out = x.root, .preset = synth::Preset::kTiny, .seed = 1});
    x.ds = store::openDataset(x.root);
    SceneRunParams params;
    params.pictures = false;  // tests/pipeline/test_scene_pictures.cpp covers them
    x.run = runScene(x.ds.scenes.at(0), x.ds.classes, x.out, nullptr, params);
    return x;
  }();
  return s;
}

TEST(SceneRun, PredictsEveryStepInInputOrder) {
  const Shared& s = shared();
  const store::Scene& scene = s.ds.scenes.at(0);
  ASSERT_EQ(s.run.steps.size(), scene.steps.size() - 1);
  for (const auto& st : scene.steps) {
    const PointCloud gt = io::readPointCloud(st.ply.string());
    const PointCloud pred = io::readPointCloud(scenePredictionPath(s.out, scene.name, st.k).string(), {.require_labels = true});
    ASSERT_EQ(pred.size(), gt.size()) << st.k;
    for (std::size_t i = 0; i < gt.size(); i += 97) ASSERT_EQ(pred.positions[i], gt.positions[i]);
    if (st.k > 0) {
      EXPECT_TRUE(stdfs::is_regular_file(sceneRecordPath(s.out, scene.name, st.k)));
    }
  }
  EXPECT_TRUE(stdfs::is_regular_file(sceneModelPath(s.out, scene.name) / "model.json"));
  EXPECT_TRUE(s.run.pictures.empty());
}

TEST(SceneRun, BeatsTheNoMotionBaseline) {
  const Shared& s = shared();
  const std::string name = s.ds.scenes.at(0).name;
  eval::DatasetEvalParams ep;
  ep.scenes = {name};
  const eval::EvalReport ours = eval::evaluateDataset(s.root, s.run.predictions, ep);
  const stdfs::path bdir = s.out / "baseline";
  eval::BaselineRunParams bp;
  bp.scenes = {name};
  eval::runStaticBaseline(s.root, bdir, bp);
  const eval::EvalReport base = eval::evaluateDataset(s.root, bdir, ep);
  const auto& o = ours.overall;
  const auto& b = base.overall;
  // Whole-scan metrics never below doing nothing (a small tolerance for label noise at borders).
  EXPECT_GE(o.instance_transfer.mean, b.instance_transfer.mean - 0.01);
  EXPECT_GE(o.variants.at(0).semantic_label.mean_iou, b.variants.at(0).semantic_label.mean_iou - 0.01);
  // Objects that moved: tracked, where the baseline loses them.
  ASSERT_GT(o.instance_transfer.moved_instances, 0u);
  EXPECT_GT(o.instance_transfer.moved_mean, b.instance_transfer.moved_mean + 0.2);
  EXPECT_GT(o.instance_transfer.moved_mean, 0.6);
}

// The demo's scene: a lamp carried on a desk at step 1 is taken away at step 2. The arrangement keeps it on
// the desk (its base still near the desk top), the segmentation gives it no points: it must be reported gone.
TEST(SceneRun, RemovedObjectsAreReportedDisappeared) {
  const Shared& s = shared();
  const store::Scene& scene = s.ds.scenes.at(0);
  ASSERT_TRUE(scene.truth.has_value());
  const auto truth = eval::loadTruthChanges(*scene.truth);
  std::size_t removed = 0;
  for (const StepRecord& rec : s.run.steps) {
    for (const std::int32_t uid : truth.at(rec.k).disappeared) {
      ++removed;
      const auto it = std::find_if(rec.changes.begin(), rec.changes.end(), [&](const ObjectChange& c) { return c.uid == uid; });
      ASSERT_NE(it, rec.changes.end()) << "step " << rec.k << ": uid " << uid << " is not in the change report";
      EXPECT_EQ(it->kind, ChangeKind::kDisappeared) << "step " << rec.k << ": uid " << uid << " was removed";
    }
  }
  EXPECT_GE(removed, 1u) << "the tiny scene of seed 1 removes an object";
  const TemporalModel model = store::loadModel(sceneModelPath(s.out, scene.name));
  // Gone at the last step: the final arrangement leaves it out.
  for (const std::int32_t uid : truth.at(static_cast<int>(scene.steps.size()) - 1).disappeared)
    EXPECT_EQ(model.arrangements.back().find(uid), nullptr) << uid;
}

// The change report a person reads first: every object found moved is listed from where to where, and
// set beside the truth (eval's change checks) it went where truth.json moved it. Engine places are the
// object frame's origin (the x-z centroid of its first points), the truth's the template's origin (below
// the footprint centre): they differ by that offset, turned with the object, so positions are compared
// within 0.3 m and the move's distance within 0.1 m. The turn is compared for chairs only (within 10
// degrees): desks, tables and lamps look the same turned by 180 degrees or any angle, so their yaw is the
// engine's choice.
TEST(SceneRun, MovedObjectsAreListedFromWhereTheTruthHadThemToWhereItMovedThem) {
  const Shared& s = shared();
  const eval::EvalReport report = eval::evaluateDataset(s.root, s.out);  // the step records beside the predictions
  std::size_t ok_moves = 0, ok_chair_moves = 0, lines = 0;
  for (const auto& step : report.steps) {
    const StepRecord& rec = s.run.steps.at(static_cast<std::size_t>(step.metrics.k - 1));
    for (const ObjectChange& c : rec.changes) {
      EXPECT_EQ(c.from.has_value(), c.kind != ChangeKind::kAppeared && c.kind != ChangeKind::kSeen) << "uid " << c.uid;
      EXPECT_EQ(c.to.has_value(), c.kind != ChangeKind::kDisappeared) << "uid " << c.uid;
      if (c.from && c.to) {
        EXPECT_NEAR(std::hypot(c.to->x - c.from->x, c.to->z - c.from->z), c.distance, 1e-9);
      }
    }
    for (const eval::ChangeCheck& c : step.change_checks) {
      ++lines;
      if (c.verdict != eval::ChangeCheck::Verdict::kOk || !c.engine || c.engine->kind != eval::ReportedKind::kMoved) continue;
      ASSERT_TRUE(c.truth && c.truth->from && c.truth->to && c.engine->from && c.engine->to);
      ++ok_moves;
      EXPECT_NEAR(c.engine->distance, c.truth->distance, 0.1) << "uid " << c.uid;
      if (c.class_id == 5) {
        ++ok_chair_moves;
        EXPECT_LT(std::abs(std::remainder(c.engine->yaw_deg - c.truth->yaw_deg, 360.0)), 10.0) << "uid " << c.uid;
      }
      EXPECT_LT(std::hypot(c.engine->from->x - c.truth->from->x, c.engine->from->z - c.truth->from->z), 0.3) << "uid " << c.uid;
      EXPECT_LT(std::hypot(c.engine->to->x - c.truth->to->x, c.engine->to->z - c.truth->to->z), 0.3) << "uid " << c.uid;
    }
    // Every true change of the step is on a line of the list (found, missed or of another kind).
    const auto truth = eval::loadTruthChanges(*s.ds.scenes.at(0).truth).at(step.metrics.k);
    for (const std::int32_t id : truth.moved) {
      const bool listed = std::any_of(step.change_checks.begin(), step.change_checks.end(),
                                      [&](const eval::ChangeCheck& c) { return c.instance == id && c.truth; });
      EXPECT_TRUE(listed) << "step " << step.metrics.k << ": instance " << id << " moved and is not in the list";
    }
  }
  EXPECT_GE(ok_moves, 2u) << "the tiny scene of seed 1 has moves the engine finds";
  EXPECT_GE(ok_chair_moves, 1u);
  EXPECT_GE(lines, ok_moves);
}

// A copy of the shared dataset in `dir` / "data", the scans of steps `first` on rewritten after `edit`.
store::Dataset editedCopy(const stdfs::path& dir, std::size_t first, const std::function<void(PointCloud&)>& edit) {
  stdfs::copy(shared().root, dir / "data", stdfs::copy_options::recursive);
  store::Dataset ds = store::openDataset(dir / "data");
  const auto& steps = ds.scenes.at(0).steps;
  for (std::size_t k = first; k < steps.size(); ++k) {
    PointCloud c = io::readPointCloud(steps[k].ply.string());
    edit(c);
    io::writePly(steps[k].ply.string(), c, {.reference_layout = c.hasNormals()});
  }
  return ds;
}

// The run on the edited copy `data` scores the four metrics within 0.01 of the shared run.
void expectTheSharedRunsMetrics(const stdfs::path& data, const SceneRunResult& run) {
  const Shared& s = shared();
  eval::DatasetEvalParams ep;
  ep.scenes = {s.ds.scenes.at(0).name};
  const auto shared_run = eval::evaluateDataset(s.root, s.run.predictions, ep).overall;
  const auto edited = eval::evaluateDataset(data, run.predictions, ep).overall;
  EXPECT_NEAR(edited.instance_transfer.mean, shared_run.instance_transfer.mean, 0.01);
  EXPECT_NEAR(edited.instance_transfer.moved_mean, shared_run.instance_transfer.moved_mean, 0.01);
  EXPECT_NEAR(edited.variants.at(0).semantic_label.mean_iou, shared_run.variants.at(0).semantic_label.mean_iou, 0.01);
  EXPECT_NEAR(edited.variants.at(0).semantic_instance.ap50, shared_run.variants.at(0).semantic_instance.ap50, 0.01);
}

// The same scene from scans without normals (ScanNet and 3RScan label files have none): the step estimates
// them and says so, and every metric stays within 0.01 of the run with the scanner's normals.
TEST(SceneRun, ScansWithoutNormalsScoreAsWithThem) {
  const Shared& s = shared();
  const stdfs::path dir = fixtures::freshDir("scene_run_no_normals");
  const store::Dataset ds = editedCopy(dir, 0, [](PointCloud& c) { c.normals.clear(); });
  ASSERT_FALSE(io::readPointCloud(ds.scenes.at(0).steps.at(1).ply.string()).hasNormals());
  SceneRunParams params;
  params.pictures = false;
  const SceneRunResult run = runScene(ds.scenes.at(0), ds.classes, dir / "out", nullptr, params);
  for (const StepRecord& rec : run.steps) EXPECT_TRUE(rec.normals_estimated) << rec.k;
  for (const StepRecord& rec : s.run.steps) EXPECT_FALSE(rec.normals_estimated) << rec.k;
  expectTheSharedRunsMetrics(dir / "data", run);
}

// A room synthesised with `params` (out and still set here) in a fresh test folder, nothing moving.
struct StillRoom {
  stdfs::path dir;
  store::Dataset ds;
};
StillRoom stillRoom(const std::string& name, synth::DatasetParams params) {
  StillRoom r{.dir = fixtures::freshDir(name), .ds = {}};
  params.out = r.dir / "data";
  params.still = true;
  synth::writeDataset(params);
  r.ds = store::openDataset(r.dir / "data");
  return r;
}

// The tiny room scanned four times while nothing moves (`synth --still`: only the scans' paths and coverage
// differ): no object is reported moved, appeared or gone, no object is added, every step scores at least
// the no-motion baseline, and no pose drifts from step 0 over the three steps.
TEST(SceneRun, AStillRoomScannedAgainReportsNoChangeAndDoesNotDrift) {
  const StillRoom room = stillRoom("scene_run_still", {.preset = synth::Preset::kTiny, .seed = 1, .steps = 4});
  const stdfs::path& dir = room.dir;
  const store::Dataset& ds = room.ds;
  const store::Scene& scene = ds.scenes.at(0);
  ASSERT_EQ(scene.steps.size(), 4u);
  ASSERT_TRUE(scene.truth.has_value());
  for (const auto& [k, t] : eval::loadTruthChanges(*scene.truth))
    ASSERT_TRUE(t.moved.empty() && t.disappeared.empty() && t.appeared.empty()) << "the truth changes nothing; step " << k;
  SceneRunParams params;
  params.pictures = false;
  const SceneRunResult run = runScene(scene, ds.classes, dir / "out", nullptr, params);
  ASSERT_EQ(run.steps.size(), 3u);
  for (const StepRecord& rec : run.steps)
    for (const ObjectChange& c : rec.changes)
      EXPECT_EQ(c.kind, ChangeKind::kUnchanged) << "step " << rec.k << ": uid " << c.uid << " " << changeKindName(c.kind);
  const TemporalModel model = store::loadModel(sceneModelPath(dir / "out", scene.name));
  const Arrangement& first = model.arrangements.front();
  const Arrangement& last = model.arrangements.back();
  EXPECT_EQ(last.placements.size(), first.placements.size());
  for (const Placement& p : first.placements) {
    const Placement* q = last.find(p.uid);
    ASSERT_NE(q, nullptr) << "uid " << p.uid << " lost";
    EXPECT_LT(p.pose.floorDistanceTo(q->pose), params.step.unmoved_distance) << "uid " << p.uid;
    EXPECT_LT(std::abs(arrange::yawDelta(p.pose, q->pose)), params.step.unmoved_yaw) << "uid " << p.uid;
  }
  eval::DatasetEvalParams ep;
  const eval::EvalReport ours = eval::evaluateDataset(dir / "data", run.predictions, ep);
  eval::runStaticBaseline(dir / "data", dir / "baseline", {});
  const eval::EvalReport base = eval::evaluateDataset(dir / "data", dir / "baseline", ep);
  ASSERT_EQ(ours.by_step.size(), base.by_step.size());
  for (std::size_t i = 0; i < ours.by_step.size(); ++i) {
    EXPECT_GE(ours.by_step[i].instance_transfer.mean, base.by_step[i].instance_transfer.mean) << "step index " << i;
    EXPECT_GE(ours.by_step[i].variants.at(0).semantic_label.mean_iou, base.by_step[i].variants.at(0).semantic_label.mean_iou)
        << "step index " << i;
  }
}

// A still cluttered room (seed 5): its rescans miss a region each (a wedge or a disc of the floor plan,
// nothing there, not even floor). An object there is not seen for a step; it is never reported gone at one
// step and back at the next, and the room keeps all its objects, each with its id.
TEST(SceneRun, ObjectsInARegionARescanMissedAreNotReportedGoneAndBack) {
  const StillRoom room = stillRoom("scene_run_missed_region", {.preset = synth::Preset::kCluttered, .seed = 5, .scenes = 1});
  const stdfs::path& dir = room.dir;
  const store::Dataset& ds = room.ds;
  const store::Scene& scene = ds.scenes.at(0);
  ASSERT_EQ(scene.steps.size(), 4u);
  SceneRunParams params;
  params.pictures = false;
  const SceneRunResult run = runScene(scene, ds.classes, dir / "out", nullptr, params);
  ASSERT_EQ(run.steps.size(), 3u);
  std::size_t unseen = 0;
  for (std::size_t i = 0; i + 1 < run.steps.size(); ++i)
    for (const ObjectChange& gone : run.steps[i].changes) {
      if (gone.kind != ChangeKind::kDisappeared) continue;
      for (const ObjectChange& back : run.steps[i + 1].changes)
        EXPECT_FALSE(back.uid == gone.uid && back.kind == ChangeKind::kAppeared)
            << "uid " << gone.uid << " reported gone at step " << run.steps[i].k << " and back at the next";
    }
  const TemporalModel model = store::loadModel(sceneModelPath(dir / "out", scene.name));
  std::size_t dynamic_first = 0, dynamic_last = 0;
  for (const Placement& p : model.arrangements.front().placements) dynamic_first += !model.isStatic(*model.find(p.uid));
  for (const Placement& p : model.arrangements.back().placements) dynamic_last += !model.isStatic(*model.find(p.uid));
  for (const StepRecord& rec : run.steps) unseen += rec.stayed_unseen;
  EXPECT_GE(unseen, 1u) << "the rescans of this room miss objects (seed 5: a television and a night stand at step 2)";
  EXPECT_GE(dynamic_last + 2, dynamic_first) << "the still room lost objects";
}

TEST(SceneRun, InterruptedAndResumedGivesTheSameFiles) {
  const Shared& s = shared();
  const store::Scene& scene = s.ds.scenes.at(0);
  ASSERT_GE(scene.steps.size(), 3u);
  const stdfs::path out = fixtures::freshDir("resume") / "out";
  SceneRunParams first;
  first.until_step = 1;  // as if killed after step 1
  first.pictures = false;
  const SceneRunResult a = runScene(scene, s.ds.classes, out, nullptr, first);
  ASSERT_EQ(a.steps.size(), 1u);
  // A half-written leftover of the killed step must not confuse the resumed run.
  fs::writeFileAtomic(out / scene.name / "predictions" / (scene.name + "_2.ply.tmp-1-0"), std::string("garbage"));
  // Resuming with other options is refused (naming the record), never a silent mix of two configurations.
  SceneRunParams other;
  other.pictures = false;
  other.options = "seed=2";
  const std::string msg = fixtures::ioErrorOf([&] { runScene(scene, s.ds.classes, out, nullptr, other); });
  EXPECT_TRUE(fixtures::contains(msg, scene.name + "_1.json")) << msg;
  EXPECT_TRUE(fixtures::contains(msg, "seed=2")) << msg;
  SceneRunParams again;
  again.pictures = false;
  const SceneRunResult b = runScene(scene, s.ds.classes, out, nullptr, again);
  EXPECT_EQ(b.resumed, 1u);
  ASSERT_EQ(b.steps.size(), scene.steps.size() - 1);
  for (const auto& st : scene.steps) {
    EXPECT_EQ(fs::readFile(scenePredictionPath(out, scene.name, st.k)),
              fs::readFile(scenePredictionPath(s.out, scene.name, st.k)))
        << "step " << st.k;
  }
  EXPECT_EQ(fs::readFile(sceneModelPath(out, scene.name) / "model.json"),
            fs::readFile(sceneModelPath(s.out, scene.name) / "model.json"));
  for (std::size_t i = 0; i < b.steps.size(); ++i) {
    ASSERT_EQ(b.steps[i].changes.size(), s.run.steps[i].changes.size());
    for (std::size_t c = 0; c < b.steps[i].changes.size(); ++c) {
      EXPECT_EQ(b.steps[i].changes[c].uid, s.run.steps[i].changes[c].uid);
      EXPECT_EQ(b.steps[i].changes[c].kind, s.run.steps[i].changes[c].kind);
    }
  }
}

// A scene of mesh scans (each step's labelled room mesh, as ScanNet and 3RScan give theirs): every
// prediction is the step's mesh, same vertices and faces, labelled mostly as the mesh's own labels say;
// the records say mesh_vertices; the samples go beside each record; and a run stopped after step 1 and
// resumed (from those samples, not the vertices) writes the same files as the uninterrupted one.
TEST(SceneRun, MeshScansAreLabelledOnTheirVerticesAndResumeExactly) {
  const stdfs::path root = fixtures::freshDir("mesh_scene");
  const synth::SyntheticScene scene0 = synth::generateScene(synth::presetSceneParams(synth::Preset::kTiny, 0), 3, "rooms");
  std::vector<TriangleMesh> meshes;
  for (int k = 0; k < static_cast<int>(scene0.steps.size()); ++k) {
    meshes.push_back(synth::stepMesh(scene0, k));
    io::writePly((root / "data" / "rooms" / "gt_segmentation" / ("rooms_" + std::to_string(k) + ".ply")).string(), meshes.back());
  }
  fs::writeFileAtomic(root / "data" / "scene_list.txt", std::string("rooms\n"));
  const store::Dataset ds = store::openDataset(root / "data");
  const store::Scene& scene = ds.scenes.at(0);
  SceneRunParams p;
  p.pictures = false;
  p.mesh_density = 2500.0;  // 2 cm, as the tiny preset's scans
  const stdfs::path whole = root / "whole", resumed = root / "resumed";
  const SceneRunResult r = runScene(scene, ds.classes, whole, nullptr, p);
  ASSERT_EQ(r.steps.size(), meshes.size() - 1);
  for (std::size_t k = 0; k < meshes.size(); ++k) {
    const io::PlyData pred = io::readPly(scenePredictionPath(whole, "rooms", static_cast<int>(k)).string(), {.require_labels = true});
    ASSERT_EQ(pred.mesh.vertices.size(), meshes[k].vertices.size()) << k;
    EXPECT_EQ(pred.mesh.faces, meshes[k].faces) << k;
    EXPECT_EQ(pred.mesh.vertices.positions, meshes[k].vertices.positions) << k;
    std::size_t labelled = 0, same = 0;
    for (std::size_t i = 0; i < meshes[k].vertices.size(); ++i) {
      if (meshes[k].vertices.instance_id[i] == kNoInstance) continue;
      ++labelled;
      same += pred.mesh.vertices.instance_id[i] == meshes[k].vertices.instance_id[i];
    }
    const double share = static_cast<double>(same) / static_cast<double>(std::max<std::size_t>(1, labelled));
    std::printf("mesh step %zu: %.4f of %zu labelled vertices keep the mesh's own id\n", k, share, labelled);
    if (k == 0) {
      EXPECT_GT(share, 0.999);  // the given labels, as given
      continue;
    }
    EXPECT_TRUE(r.steps[k - 1].mesh_vertices);
    // The pipeline's own points: the segmented samples against the mesh's labels at the same samples.
    const PointCloud truth = sampleScanMesh(meshes[k], p.mesh_density, "mesh");
    const PointCloud seg = io::readPointCloud(sceneSamplesPath(whole, "rooms", static_cast<int>(k)).string(), {.require_labels = true});
    ASSERT_EQ(seg.size(), truth.size()) << k;
    std::size_t agree = 0, with_id = 0;
    for (std::size_t i = 0; i < truth.size(); ++i) {
      if (truth.instance_id[i] == kNoInstance) continue;
      ++with_id;
      agree += seg.instance_id[i] == truth.instance_id[i];
    }
    const double sample_share = static_cast<double>(agree) / static_cast<double>(std::max<std::size_t>(1, with_id));
    std::printf("mesh step %zu: %.4f of %zu labelled samples keep the mesh's own id\n", k, sample_share, with_id);
    EXPECT_GT(sample_share, 0.8) << k;
  }
  SceneRunParams first = p;
  first.until_step = 1;
  runScene(scene, ds.classes, resumed, nullptr, first);
  const SceneRunResult b = runScene(scene, ds.classes, resumed, nullptr, p);
  EXPECT_EQ(b.resumed, 1u);
  for (int k = 0; k < static_cast<int>(meshes.size()); ++k)
    EXPECT_EQ(fs::readFile(scenePredictionPath(resumed, "rooms", k)), fs::readFile(scenePredictionPath(whole, "rooms", k))) << k;
  EXPECT_EQ(fs::readFile(sceneModelPath(resumed, "rooms") / "model.json"), fs::readFile(sceneModelPath(whole, "rooms") / "model.json"));
}

// A prediction for a mesh scan is the mesh itself: its vertices in order with the labels of their nearest
// segmented (sampled) point, its faces kept; the step record says so.
TEST(ScenePrediction, AMeshScanIsLabelledOnItsOwnVertices) {
  // A 1 m quad grid (11 x 11 vertices) on the floor, and "segmented" samples of it labelled by place.
  TriangleMesh mesh;
  for (int i = 0; i <= 10; ++i)
    for (int j = 0; j <= 10; ++j) mesh.vertices.positions.emplace_back(0.1f * float(i), 0.f, 0.1f * float(j));
  for (std::uint32_t i = 0; i < 10; ++i)
    for (std::uint32_t j = 0; j < 10; ++j) {
      const std::uint32_t a = i * 11 + j;
      mesh.faces.push_back({a, a + 1, a + 11});
      mesh.faces.push_back({a + 1, a + 12, a + 11});
    }
  StepResult r;
  Rng rng(3);
  for (int k = 0; k < 3000; ++k) {
    const Vec3f p(float(rng.uniform(0.0, 1.0)), 0.f, float(rng.uniform(0.0, 1.0)));
    r.segmented.positions.push_back(p);
    r.segmented.class_id.push_back(p.x() < 0.5f ? 3 : 7);
    r.segmented.instance_id.push_back(p.z() < 0.3f ? kNoInstance : 10 + int(p.x() * 4.f));
  }
  const TriangleMesh pred = predictionOf(r, r.segmented, OutputFrame::kScan, &mesh);
  ASSERT_EQ(pred.vertices.size(), mesh.vertices.size());
  EXPECT_EQ(pred.vertices.positions, mesh.vertices.positions);
  EXPECT_EQ(pred.faces, mesh.faces);
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
    std::size_t best = 0;  // brute force nearest, ties to the lowest index
    float d2 = std::numeric_limits<float>::infinity();
    for (std::size_t k = 0; k < r.segmented.size(); ++k) {
      const float e = (r.segmented.positions[k] - mesh.vertices.positions[v]).squaredNorm();
      if (e < d2) d2 = e, best = k;
    }
    EXPECT_EQ(pred.vertices.class_id[v], r.segmented.class_id[best]) << "vertex " << v;
    EXPECT_EQ(pred.vertices.instance_id[v], r.segmented.instance_id[best]) << "vertex " << v;
  }
  // Written with its faces and the names asked for; read back by the engine's reader of predictions.
  const stdfs::path file = fixtures::freshDir("mesh_prediction") / "p.ply";
  writePrediction(file, r, r.segmented, OutputFrame::kScan, {.label_names = {"label", "objectId"}, .mesh = &mesh}, {});
  const io::PlyData back = io::readPly(file.string(), {.require_labels = true});
  EXPECT_EQ(back.mesh.faces, mesh.faces);
  EXPECT_EQ(back.label_names.class_property, "label");
  EXPECT_EQ(back.mesh.vertices.class_id, pred.vertices.class_id);
  EXPECT_EQ(back.mesh.vertices.instance_id, pred.vertices.instance_id);
  EXPECT_EQ(io::readVertices(file.string()).size(), mesh.vertices.size());
  // Without a mesh: the segmented points, no faces.
  EXPECT_TRUE(predictionOf(r, r.segmented, OutputFrame::kScan, nullptr).faces.empty());

  StepRecord rec;
  rec.mesh_vertices = true;
  EXPECT_TRUE(parseStepRecord(stepRecordJson(rec, ClassTable::nyu40()), "mem").mesh_vertices);
  EXPECT_FALSE(parseStepRecord(stepRecordJson(StepRecord{}, ClassTable::nyu40()), "mem").mesh_vertices);
}

// --ply-names input: a dataset whose files name their labels label / objectId (ScanNet, 3RScan) gets
// predictions under those names, with the same labels as under the engine's names.
TEST(SceneRun, PredictionsKeepTheInputsLabelNames) {
  const Shared& s = shared();
  const stdfs::path dir = fixtures::freshDir("scene_run_names");
  stdfs::copy(s.root, dir / "data", stdfs::copy_options::recursive);
  const store::Dataset ds = store::openDataset(dir / "data");
  const io::PlyLabelNames names{"label", "objectId"};
  for (const auto& st : ds.scenes.at(0).steps) {
    PointCloud c = io::readPointCloud(st.ply.string());
    for (auto& id : c.instance_id)  // objectId numbers objects from 1 (0 = none)
      if (id != kNoInstance) ++id;
    io::writePly(st.ply.string(), c, {.label_names = names});
  }
  SceneRunParams params;
  params.pictures = false;
  params.input_label_names = true;
  const SceneRunResult run = runScene(ds.scenes.at(0), ds.classes, dir / "out", nullptr, params);
  params.input_label_names = false;
  const SceneRunResult plain = runScene(ds.scenes.at(0), ds.classes, dir / "plain", nullptr, params);
  ASSERT_EQ(run.steps.size(), s.run.steps.size());
  for (std::size_t k = 0; k <= run.steps.size(); ++k) {
    const std::string name = ds.scenes[0].name + "_" + std::to_string(k) + ".ply";
    const io::PlyData mine = io::readPly((run.predictions / name).string(), {.require_labels = true});
    EXPECT_EQ(mine.label_names.class_property, "label") << name;
    EXPECT_EQ(mine.label_names.instance_property, "objectId") << name;
    const std::string bytes = fs::readFile(run.predictions / name);
    EXPECT_EQ(bytes.substr(0, bytes.find("end_header")).find("_idx"), std::string::npos) << name;
    const io::PlyData ref = io::readPly((plain.predictions / name).string(), {.require_labels = true});
    EXPECT_EQ(ref.label_names.instance_property, "instance_idx") << name;
    EXPECT_EQ(mine.mesh.vertices.class_id, ref.mesh.vertices.class_id) << name;
    EXPECT_EQ(mine.mesh.vertices.instance_id, ref.mesh.vertices.instance_id) << name;
  }
}

// The model keeps the scans' colours through init and fusion.
TEST(SceneRun, TheModelKeepsTheScansColours) {
  const Shared& s = shared();
  ASSERT_TRUE(io::readPointCloud(s.ds.scenes.at(0).steps.at(1).ply.string()).hasColors());
  const TemporalModel model = store::loadModel(sceneModelPath(s.out, s.ds.scenes.at(0).name));
  std::size_t coloured = 0, fused = 0;
  for (const auto& o : model.objects) {
    coloured += o.geometry.hasColors();
    if (model.isStatic(o) || !o.geometry.hasRadius()) continue;  // radius: written by the fitted surface
    ++fused;
    EXPECT_TRUE(o.geometry.hasColors()) << "uid " << o.uid;
    const bool all_grey = std::all_of(o.geometry.colors.begin(), o.geometry.colors.end(),
                                      [](const Rgb& c) { return c == Rgb{128, 128, 128}; });
    EXPECT_FALSE(all_grey) << "uid " << o.uid;
  }
  EXPECT_GT(fused, 0u);
  EXPECT_EQ(coloured, model.objects.size());
}

// The same scene with every later scan's colours scaled per channel (another white balance and exposure):
// each step measures the scale against the model's structure, and the metrics stay within 0.01 of the run
// on the scans as synthesised.
TEST(SceneRun, ARescansWhiteBalanceIsMeasuredAndDividedOut) {
  const Shared& s = shared();
  const stdfs::path dir = fixtures::freshDir("scene_run_colour_gain");
  const Vec3f scale(0.85f, 0.92f, 0.78f);
  const store::Dataset ds = editedCopy(dir, 1, [&](PointCloud& c) {
    for (Rgb& q : c.colors)
      for (int ch = 0; ch < 3; ++ch) q[ch] = static_cast<std::uint8_t>(std::lround(q[ch] * scale[ch]));
  });
  SceneRunParams params;
  params.pictures = false;
  const SceneRunResult run = runScene(ds.scenes.at(0), ds.classes, dir / "out", nullptr, params);
  ASSERT_EQ(run.steps.size(), s.run.steps.size());
  for (std::size_t k = 0; k < run.steps.size(); ++k) {
    ASSERT_TRUE(run.steps[k].colour_gain.has_value()) << k;
    ASSERT_TRUE(s.run.steps[k].colour_gain.has_value()) << k;
    for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR((*run.steps[k].colour_gain)[ch] / (*s.run.steps[k].colour_gain)[ch], scale[ch], 0.02) << k;
  }
  expectTheSharedRunsMetrics(dir / "data", run);
}

TEST(SceneRun, StepRecordRoundTrips) {
  StepRecord r;
  r.scene = "s";
  r.k = 2;
  r.scan = "x.ply";
  r.device = "cpu";
  r.seconds = 1.5;
  r.times = {{"propose", 1.0}, {"arrange", 0.5}};
  r.changes = {{.uid = 3, .class_id = 5, .kind = ChangeKind::kMoved, .distance = 0.8, .yaw_deg = 90.0,
                .from = FloorPlace{1.0, 2.0, 0.0}, .to = FloorPlace{1.8, 2.0, 90.0}},
               {.uid = 4, .class_id = 7, .kind = ChangeKind::kDisappeared, .from = FloorPlace{-1.0, 0.5, 30.0}}};
  r.points = 10;
  r.spacing = 0.025;
  r.stayed = 4;
  r.found_again = 2;
  r.normals_estimated = true;
  r.colour_gain = Vec3f(1.02f, 0.97f, 1.0f);
  r.options = "seed=1 weights=pipeline";
  const StepRecord back = parseStepRecord(stepRecordJson(r, ClassTable::nyu40()), "mem");
  EXPECT_EQ(back.k, 2);
  EXPECT_DOUBLE_EQ(back.spacing, 0.025);
  EXPECT_EQ(back.stayed, 4u);
  EXPECT_EQ(back.found_again, 2u);
  EXPECT_TRUE(back.normals_estimated);
  ASSERT_TRUE(back.colour_gain.has_value());
  EXPECT_FLOAT_EQ(back.colour_gain->y(), 0.97f);
  ASSERT_EQ(back.changes.size(), 2u);
  EXPECT_EQ(back.changes[0].kind, ChangeKind::kMoved);
  EXPECT_DOUBLE_EQ(back.changes[0].distance, 0.8);
  EXPECT_EQ(back.changes[0].from, r.changes[0].from);
  EXPECT_EQ(back.changes[0].to, r.changes[0].to);
  EXPECT_EQ(back.changes[1].kind, ChangeKind::kDisappeared);
  EXPECT_EQ(back.changes[1].from, r.changes[1].from);
  EXPECT_FALSE(back.changes[1].to.has_value());
  EXPECT_EQ(back.times.size(), 2u);
  EXPECT_EQ(back.options, r.options);
  // A record of an earlier version (no spacing, stayed, from or to) still reads, so its run resumes.
  const StepRecord old = parseStepRecord(R"({"format": "rescan-step", "version": 1, "scene": "s", "k": 1, "scan": "s_1.ply",
    "device": "cpu", "seconds": 2, "points": 10, "static_points": 4, "labelled_points": 9, "kept_points": 3, "objects": 5,
    "oracle_static_mask": false, "stages": [{"stage": "propose", "seconds": 1}],
    "changes": [{"uid": 6, "class": 5, "class_name": "chair", "change": "moved", "distance": 0.7, "yaw_deg": 12}]})",
                                         "old.json");
  EXPECT_FALSE(old.colour_gain.has_value());
  ASSERT_EQ(old.changes.size(), 1u);
  EXPECT_EQ(old.changes[0].kind, ChangeKind::kMoved);
  EXPECT_DOUBLE_EQ(old.changes[0].distance, 0.7);
  EXPECT_FALSE(old.changes[0].from.has_value());
  EXPECT_FALSE(old.changes[0].to.has_value());
  EXPECT_THROW(parseStepRecord("{\"format\": \"other\"}", "bad.json"), IoError);
  EXPECT_THROW(parseStepRecord("not json", "bad.json"), IoError);
}

}  // namespace
}  // namespace rescan::pipeline
