// Registration of later scans to the model's frame (engine/register/registration.h) on the tiny synthetic
// preset: a step-1 scan turned about +Y (10 to 180 degrees) and shifted (up to 2 m) is found again, and a
// step on it labels every point as the step on the aligned scan does; an aligned scan is left exactly as it
// is; a square room's look-alike turns are told apart by its furniture; a scan without a floor or without
// walls is refused with its name; --no-register leaves a scan as is.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>

#include "engine/core/error.h"
#include "engine/io/ply.h"
#include "engine/pipeline/scene_run.h"
#include "engine/register/registration.h"
#include "engine/store/dataset.h"
#include "engine/store/init_model.h"
#include "engine/synth/dataset_writer.h"
#include "tests/support/fixtures.h"

namespace rescan::pipeline {
namespace {

namespace stdfs = std::filesystem;
constexpr double kDeg = std::numbers::pi / 180.0;

struct Tiny {
  TemporalModel model;
  PointCloud first, scan;  // step 0 (labelled) and step 1 (labels dropped by the step)
  StepResult aligned;      // the step on the aligned step-1 scan
};

const Tiny& tiny() {
  static const Tiny t = [] {
    Tiny x;
    const stdfs::path root = fixtures::sharedDir("registration_tiny");
    synth::writeDataset({.out = root, .preset = synth::Preset::kTiny, .seed = 1});
    const store::Dataset ds = store::openDataset(root);
    const store::Scene& scene = ds.scenes.at(0);
    x.first = io::readPointCloud(scene.steps.at(0).ply.string(), {.require_labels = true});
    x.scan = io::readPointCloud(scene.steps.at(1).ply.string());
    x.model = store::initModel(x.first, "step0").model;
    StepInput in{.model = &x.model, .scan = &x.scan, .previous_scan = &x.first, .scan_name = "step1"};
    x.aligned = runStepOnDistinctPoints(in, nullptr, {});
    return x;
  }();
  return t;
}

// The scan moved out of the model's frame: turned by yaw_deg about +Y through the origin, then shifted.
Pose motion(double yaw_deg, double x, double z) { return Pose::floor(x, z, yaw_deg * kDeg, 0.0); }

TEST(Registration, AlignedScanIsLeftExactlyAsItIs) {
  const Tiny& t = tiny();
  const StepResult& r = t.aligned;
  EXPECT_TRUE(r.registration_enabled);
  EXPECT_FALSE(r.registration.applied);
  EXPECT_TRUE(r.registration.pose == Pose::identity());
  std::printf("registration of the aligned scan: found %.4f m, %.4f deg (not applied), %.2f s\n", r.registration.found.t.norm(),
              Pose::identity().rotationAngleTo(r.registration.found) / kDeg, r.registration.seconds);
  EXPECT_LT(r.registration.found.t.norm(), 0.01);
  EXPECT_LT(std::abs(r.registration.yaw_deg), 0.5);
  EXPECT_GT(r.registration.static_score, 0.7);
  ASSERT_EQ(r.segmented.size(), t.scan.size());
  EXPECT_EQ(r.segmented.positions, t.scan.positions);  // not moved by a float's width
  ASSERT_FALSE(r.times.empty());
  EXPECT_EQ(r.times.front().stage, "register");
}

TEST(Registration, FindsTurnedAndShiftedScans) {
  const Tiny& t = tiny();
  const struct {
    double yaw, x, z;
  } cases[] = {{10, 0.3, -0.2}, {20, 0.5, 0.0}, {45, -1.0, 0.8}, {90, 1.5, 1.2}, {135, -0.4, -2.0}, {180, 2.0, 0.0},
               {-100, -1.4, 1.4}};
  for (const auto& c : cases) {
    const Pose m = motion(c.yaw, c.x, c.z);
    const PointCloud moved = transformed(t.scan, m);
    const registration::Registration g = registration::registerScan(t.model, moved, nullptr, "moved");
    ASSERT_TRUE(g.applied) << c.yaw;
    // found * m is the identity up to the registration's noise.
    const Pose residual = g.pose * m;
    std::printf("registration: yaw %6.1f shift (%5.2f, %5.2f): residual %.4f m, %.4f deg; score %.3f, %zu candidates, %.2f s\n",
                c.yaw, c.x, c.z, residual.t.norm(), Pose::identity().rotationAngleTo(residual) / kDeg, g.static_score,
                g.candidates, g.seconds);
    EXPECT_LT(residual.t.norm(), 0.02) << "yaw " << c.yaw << " shift " << c.x << ", " << c.z;
    EXPECT_LT(Pose::identity().rotationAngleTo(residual), 0.3 * kDeg) << "yaw " << c.yaw;
  }
}

// A square room (fixtures::segmentedRoom: 4 x 4 m, walls alike on every side): its static structure looks
// the same at 0, 90, 180 and 270 degrees, and only the furniture (which stayed) tells the turns apart.
TEST(Registration, SymmetricRoomIsToldApartByTheFurniture) {
  const PointCloud room = fixtures::segmentedRoom(0.04f);
  const TemporalModel model = store::initModel(room, "room").model;
  for (const double yaw : {90.0, 180.0, 270.0}) {
    const Pose m = motion(yaw, 0.6, -0.9);
    const registration::Registration g = registration::registerScan(model, transformed(room, m), nullptr, "room");
    const Pose residual = g.pose * m;
    EXPECT_LT(residual.t.norm(), 0.02) << yaw;
    EXPECT_LT(Pose::identity().rotationAngleTo(residual), 0.5 * kDeg) << yaw;
    EXPECT_GT(g.full_score, 0.0) << yaw;  // the tie was there and was broken by every point
  }
}

// Share of points whose instance label differs between two segmentations of the same points.
double disagreement(const PointCloud& a, const PointCloud& b) {
  EXPECT_EQ(a.size(), b.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < a.size() && i < b.size(); ++i) differ += a.instance_id[i] != b.instance_id[i];
  return static_cast<double>(differ) / static_cast<double>(std::max<std::size_t>(a.size(), 1));
}

TEST(Registration, StepOnAMovedScanLabelsAsOnTheAlignedOne) {
  const Tiny& t = tiny();
  for (const Pose& m : {motion(90, 1.5, -0.5), motion(180, -2.0, 1.0)}) {
    const PointCloud moved = transformed(t.scan, m);
    StepInput in{.model = &t.model, .scan = &moved, .previous_scan = &t.first, .scan_name = "moved"};
    const StepResult r = runStepOnDistinctPoints(in, nullptr, {});
    ASSERT_TRUE(r.registration.applied);
    // The registered scan is the aligned one up to float rounding and the registration's millimetres, so
    // a border point may fall on the other side of a threshold: a tolerance of 0.5% of the points.
    const double differ = disagreement(r.segmented, t.aligned.segmented);
    std::printf("step on a moved scan (yaw %.1f deg): %.5f of the points labelled otherwise than on the aligned scan\n",
                -r.registration.yaw_deg, differ);
    EXPECT_LT(differ, 0.005);
    std::size_t moved_objects = 0;
    for (const ObjectChange& c : r.changes) moved_objects += c.kind == ChangeKind::kMoved;
    std::size_t moved_aligned = 0;
    for (const ObjectChange& c : t.aligned.changes) moved_aligned += c.kind == ChangeKind::kMoved;
    EXPECT_EQ(moved_objects, moved_aligned);
    // In the scan's frame: the moved file's points as given, the labels of the step.
    const PointCloud own = segmentedIn(r, moved, OutputFrame::kScan);
    EXPECT_EQ(own.positions, moved.positions);
    EXPECT_EQ(own.instance_id, r.segmented.instance_id);
    // The record keeps the pose, so a prediction written in the scan's frame goes back to the model's.
    const StepRecord rec = parseStepRecord(stepRecordJson(makeStepRecord(r, "s", 1, "moved", moved.size()), t.model.classes), "rec");
    EXPECT_TRUE(rec.registration.applied);
    EXPECT_EQ(rec.frame, "scan");
    EXPECT_TRUE(rec.registration.pose.isApprox(r.registration.pose, 1e-12));
    const PointCloud back = predictionInModelFrame(own, rec);
    ASSERT_EQ(back.size(), r.segmented.size());
    EXPECT_EQ(back.positions, r.segmented.positions);
  }
}

TEST(Registration, NoRegisterLeavesTheScanAsIs) {
  const Tiny& t = tiny();
  const PointCloud moved = transformed(t.scan, motion(30, 0.7, 0.0));
  StepParams p;
  p.registration.enabled = false;
  StepParams cheap = p;  // only the registration matters here
  cheap.arrange.iterations = 0;
  StepInput in{.model = &t.model, .scan = &moved, .previous_scan = &t.first, .scan_name = "moved"};
  const StepResult r = runStep(in, nullptr, cheap);
  EXPECT_FALSE(r.registration_enabled);
  EXPECT_FALSE(r.registration.applied);
  EXPECT_EQ(r.segmented.positions, moved.positions);
  for (const StageTime& s : r.times) EXPECT_NE(s.stage, "register");
}

TEST(Registration, RefusesAScanItCannotRegisterNamingIt) {
  const Tiny& t = tiny();
  // Walls alone (the truth's class 1: no horizontal surface at all; a scan cut above the floor still shows
  // its ceiling and table tops, which the floor finder takes and ICP corrects), and the floor alone.
  PointCloud no_floor, no_walls;
  const Aabb box = bounds(t.scan);
  ASSERT_TRUE(t.scan.hasClasses());
  for (std::size_t i = 0; i < t.scan.size(); ++i) {
    if (t.scan.class_id[i] == 1) no_floor.appendFrom(t.scan, i);
    if (t.scan.positions[i].y() < box.min.y() + 0.3f) no_walls.appendFrom(t.scan, i);
  }
  ASSERT_GT(no_floor.size(), 1000u);
  const std::string a = fixtures::messageOf<IoError>(
      [&] { registration::registerScan(t.model, no_floor, nullptr, "scans/no_floor.ply"); }, "IoError");
  EXPECT_NE(a.find("scans/no_floor.ply: cannot register"), std::string::npos) << a;
  EXPECT_NE(a.find("no floor"), std::string::npos) << a;
  const std::string b = fixtures::messageOf<IoError>(
      [&] { registration::registerScan(t.model, no_walls, nullptr, "scans/floor_only.ply"); }, "IoError");
  EXPECT_NE(b.find("scans/floor_only.ply: cannot register"), std::string::npos) << b;
  EXPECT_NE(b.find("yaw"), std::string::npos) << b;
}

// A scene whose later scans are turned and shifted: predictions in the scans' own frame (their points as in
// their files), the records keep the transform, and a run stopped after step 1 and resumed (the previous
// scan read back from a scan-frame prediction) writes the same step 2 as an uninterrupted run.
TEST(Registration, SceneRunOnTurnedScansResumesInTheModelFrame) {
  const stdfs::path dir = fixtures::freshDir("registration_scene");
  synth::writeDataset({.out = dir / "data", .preset = synth::Preset::kTiny, .seed = 1});
  store::Dataset ds = store::openDataset(dir / "data");
  const store::Scene& scene = ds.scenes.at(0);
  const Pose m = motion(-70, 0.8, -1.1);
  for (std::size_t k = 1; k < scene.steps.size(); ++k) {
    const std::string path = scene.steps[k].ply.string();
    io::writePly(path, transformed(io::readPointCloud(path), m));
  }
  SceneRunParams params;
  params.pictures = false;
  params.step.arrange.iterations = 2000;  // the same in both runs; shorter
  const SceneRunResult whole = runScene(scene, ds.classes, dir / "whole", nullptr, params);
  SceneRunParams first = params;
  first.until_step = 1;
  runScene(scene, ds.classes, dir / "parts", nullptr, first);
  const SceneRunResult rest = runScene(scene, ds.classes, dir / "parts", nullptr, params);
  EXPECT_EQ(rest.resumed, 1u);
  ASSERT_EQ(whole.steps.size(), 2u);
  for (const StepRecord& r : whole.steps) {
    EXPECT_TRUE(r.registration.applied) << r.k;
    EXPECT_NEAR(r.registration.yaw_deg, 70.0, 0.1) << r.k;
    EXPECT_EQ(r.frame, "scan");
  }
  const int last = static_cast<int>(scene.steps.size()) - 1;
  for (int k = 1; k <= last; ++k) {
    const PointCloud truth = io::readPointCloud(scene.steps[static_cast<std::size_t>(k)].ply.string());
    const PointCloud a = io::readPointCloud(scenePredictionPath(dir / "whole", scene.name, k).string(), {.require_labels = true});
    const PointCloud b = io::readPointCloud(scenePredictionPath(dir / "parts", scene.name, k).string(), {.require_labels = true});
    EXPECT_EQ(a.positions, truth.positions) << k;  // the scan's own frame
    EXPECT_EQ(a.instance_id, b.instance_id) << k;
    // Labels of the turned scan as of the aligned one: truth instances mostly found again.
    std::size_t agree = 0, labelled = 0;
    for (std::size_t i = 0; i < truth.size(); ++i)
      if (truth.instance_id[i] != kNoInstance) {
        ++labelled;
        agree += a.instance_id[i] == truth.instance_id[i];
      }
    EXPECT_GT(static_cast<double>(agree) / static_cast<double>(labelled), 0.9) << k;
  }
}

}  // namespace
}  // namespace rescan::pipeline
