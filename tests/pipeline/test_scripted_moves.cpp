// Scripted moves, end to end: a cluttered room whose second step is written by hand rather than drawn at
// random, scanned by the synthetic scanner and run through the whole pipeline. A desk (or table) with at
// least three props on it moves 1.5 m and turns by 90 degrees; the props ride along. Every one of them keeps
// its id at its new place, the objects that stayed keep theirs, and the change report names the desk moved.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <numbers>
#include <optional>
#include <string>

#include "engine/core/fs.h"
#include "engine/core/random.h"
#include "engine/io/ply.h"
#include "engine/pipeline/scene_run.h"
#include "engine/store/dataset.h"
#include "engine/synth/dataset_writer.h"
#include "engine/synth/scanner.h"
#include "engine/synth/scene.h"
#include "tests/support/fixtures.h"

namespace rescan::pipeline {
namespace {

namespace stdfs = std::filesystem;

struct Scripted {
  synth::SyntheticScene scene;
  std::int32_t support = kNoInstance;
  std::vector<std::int32_t> props;  // annotated objects resting on the support
};

// `support` and every instance resting on it, directly or on something that does.
std::vector<std::int32_t> withRiders(const synth::Step& step, std::int32_t support) {
  std::vector<std::int32_t> out = {support};
  for (bool grew = true; grew;) {
    grew = false;
    for (const synth::ObjectState& o : step.objects)
      if (o.carrier != kNoInstance && std::find(out.begin(), out.end(), o.carrier) != out.end() &&
          std::find(out.begin(), out.end(), o.instance) == out.end()) {
        out.push_back(o.instance);
        grew = true;
      }
  }
  return out;
}

// `s` with a second step: the support and what rests on it turned by `yaw` about the support's centre and
// shifted by `shift` (x, z), the rest as in step 0. Up to two movable objects standing where the support
// goes are taken out of the room (from both steps, with what rests on them); empty when the support does
// not fit there then.
std::optional<synth::SyntheticScene> withSupportMoved(synth::SyntheticScene s, std::int32_t support, double yaw, const Eigen::Vector2d& shift) {
  synth::Step first = s.steps.at(0);
  const synth::ObjectState* sup = first.find(support);
  const Pose move = Pose::floor(sup->pose.t.x() + shift.x(), sup->pose.t.z() + shift.y(), yaw) * Pose::floor(-sup->pose.t.x(), -sup->pose.t.z(), 0.0);
  const std::vector<std::int32_t> riding = withRiders(first, support);
  const auto isRiding = [&](std::int32_t id) { return std::find(riding.begin(), riding.end(), id) != riding.end(); };
  const synth::ObjectBox target = synth::objectBox(s.templates[sup->template_index], move * sup->pose);
  std::vector<std::int32_t> gone;
  for (const synth::ObjectState& o : first.objects) {
    const synth::Template& t = s.templates[o.template_index];
    if (isRiding(o.instance) || t.class_id == 1 || t.class_id == 2 || !synth::boxesOverlap(target, synth::objectBox(t, o.pose), 0.03f)) continue;
    if (t.is_static || synth::isRoomStructure(t) || o.carrier != kNoInstance) return std::nullopt;
    for (const std::int32_t id : withRiders(first, o.instance)) gone.push_back(id);
  }
  if (gone.size() > 4) return std::nullopt;
  std::erase_if(first.objects, [&](const synth::ObjectState& o) { return std::find(gone.begin(), gone.end(), o.instance) != gone.end(); });
  synth::Step next;
  next.objects = first.objects;
  for (synth::ObjectState& o : next.objects)
    if (isRiding(o.instance)) o.pose = move * o.pose;
  const synth::ObjectState* moved = next.find(support);
  if (!synth::poseFits(s.templates, next.objects, s.room, s.keep_out, moved->template_index, moved->pose, riding, kNoInstance, 0.03f))
    return std::nullopt;
  for (const std::int32_t id : riding)
    next.changes.push_back({.instance = id, .type = id == support ? synth::ChangeType::kMoved : synth::ChangeType::kCarried,
                            .other = id == support ? kNoInstance : next.find(id)->carrier, .distance = shift.norm(), .yaw_deg = 90.0});
  next.changed_since_0 = synth::changedSince(first, next);
  s.steps = {first, next};
  s.meshes = {synth::stepMesh(s, 0), synth::stepMesh(s, 1)};
  return s;
}

// The first cluttered room (of seeds 1-8, rooms 0-7) with a desk carrying at least three annotated props
// that can move 1.5 m and turn 90 degrees within the room.
Scripted scriptedScene() {
  for (std::uint64_t seed = 1; seed <= 8; ++seed)
    for (int room = 0; room < synth::presetSceneCount(synth::Preset::kCluttered); ++room) {
      synth::SceneParams sp = synth::presetSceneParams(synth::Preset::kCluttered, room);
      sp.steps = 1;
      const synth::SyntheticScene scene = synth::generateScene(sp, hashIndex(seed, std::uint64_t(room)), "scripted_desk");
      const synth::Step& first = scene.steps.at(0);
      std::map<std::int32_t, std::vector<std::int32_t>> riders;
      for (const synth::ObjectState& o : first.objects)
        if (o.carrier != kNoInstance && scene.templates[o.template_index].class_id > 0) riders[o.carrier].push_back(o.instance);
      for (const auto& [support, props] : riders) {
        if (props.size() < 3 || scene.templates[first.find(support)->template_index].kind != synth::Kind::kDesk) continue;
        for (int dir = 0; dir < 32; ++dir)
          for (const double yaw : {std::numbers::pi / 2, -std::numbers::pi / 2}) {
            const double a = dir * std::numbers::pi / 16;
            if (auto moved = withSupportMoved(scene, support, yaw, 1.5 * Eigen::Vector2d(std::cos(a), std::sin(a))))
              return {.scene = std::move(*moved), .support = support, .props = props};
          }
      }
    }
  return {};
}

// The scene's two scans with their ground truth, as `rescan synth` writes a dataset.
store::Dataset writeScripted(const Scripted& s, const stdfs::path& root) {
  const synth::ScanParams scan = synth::presetScanParams(synth::Preset::kCluttered);
  const stdfs::path dir = root / s.scene.name;
  std::vector<std::size_t> points;
  for (int k = 0; k < 2; ++k) {
    const synth::ScanResult r = synth::scanScene(s.scene, k, scan, 17);
    const std::string base = s.scene.name + "_" + std::to_string(k);
    io::writePly((dir / "gt_segmentation" / (base + ".ply")).string(), r.cloud);
    fs::writeFileAtomic(dir / "gt_segmentation" / (base + ".txt"), synth::equivalenceText(s.scene, k));
    points.push_back(r.cloud.size());
  }
  fs::writeFileAtomic(dir / "truth.json", synth::truthJson(s.scene, "scripted", 17, points));
  fs::writeFileAtomic(root / "nyu40_classes.txt", synth::classListText());
  fs::writeFileAtomic(root / "scene_list.txt", s.scene.name + "\n");
  return store::openDataset(root);
}

// Of the ground truth's points of `instance`, the share predicted as `instance`, and of the points predicted
// as `instance`, the share that are the ground truth's.
struct Overlap {
  double recall = 0.0, precision = 0.0;
};
Overlap overlapOf(const PointCloud& truth, const PointCloud& predicted, std::int32_t instance) {
  std::size_t both = 0, in_truth = 0, in_pred = 0;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const bool t = truth.instance_id[i] == instance, p = predicted.instance_id[i] == instance;
    both += t && p;
    in_truth += t;
    in_pred += p;
  }
  return {in_truth ? double(both) / double(in_truth) : 0.0, in_pred ? double(both) / double(in_pred) : 0.0};
}

TEST(ScriptedMoves, ADeskWithThreePropsMovedAndTurnedKeepsEveryId) {
  const Scripted s = scriptedScene();
  ASSERT_NE(s.support, kNoInstance) << "no cluttered room with a support carrying three props that can move";
  const stdfs::path dir = fixtures::freshDir("scripted_desk");
  const store::Dataset ds = writeScripted(s, dir / "data");
  SceneRunParams params;
  params.pictures = false;
  const SceneRunResult run = runScene(ds.scenes.at(0), ds.classes, dir / "out", nullptr, params);
  ASSERT_EQ(run.steps.size(), 1u);
  const PointCloud truth = io::readPointCloud(ds.scenes.at(0).steps.at(1).ply.string());
  const PointCloud predicted = io::readPointCloud(scenePredictionPath(dir / "out", ds.scenes.at(0).name, 1).string());
  ASSERT_EQ(truth.size(), predicted.size());
  std::vector<std::int32_t> moved = s.props;
  moved.push_back(s.support);
  for (const std::int32_t id : moved) {
    const std::size_t n = std::count(truth.instance_id.begin(), truth.instance_id.end(), id);
    if (n < 30) continue;  // hidden in this scan (under another prop, behind the desk)
    const Overlap o = overlapOf(truth, predicted, id);
    EXPECT_GE(o.recall, 0.7) << "instance " << id << (id == s.support ? " (the support)" : " (a prop)") << ", " << n << " points";
    EXPECT_GE(o.precision, 0.7) << "instance " << id << (id == s.support ? " (the support)" : " (a prop)") << ", " << n << " points";
  }
  // The support is reported moved; the objects that stayed keep their ids and points, all but at most one
  // (a bag on another desk, first seen from one side, keeps half of its points: the rest joins a part of the
  // desk its model lacks and becomes a new object). Before the label fill measured missing parts against
  // the class's largest model, a chair first seen from behind lost its seat and legs to a new object too.
  const bool support_moved = std::any_of(run.steps[0].changes.begin(), run.steps[0].changes.end(), [&](const ObjectChange& c) {
    return c.uid == s.support && c.kind == ChangeKind::kMoved;
  });
  EXPECT_TRUE(support_moved);
  std::size_t stayed = 0, disturbed = 0;
  std::string which;
  for (const synth::ObjectState& o : s.scene.steps.at(1).objects) {
    const std::size_t n = std::count(truth.instance_id.begin(), truth.instance_id.end(), o.instance);
    if (std::find(moved.begin(), moved.end(), o.instance) != moved.end() || s.scene.templates[o.template_index].class_id <= 2 || n < 100)
      continue;
    ++stayed;
    const Overlap ov = overlapOf(truth, predicted, o.instance);
    if (std::min(ov.recall, ov.precision) < 0.7) {
      ++disturbed;
      which += " " + std::to_string(o.instance) + " (recall " + std::to_string(ov.recall) + ", precision " + std::to_string(ov.precision) + ")";
    }
  }
  EXPECT_GT(stayed, 10u);
  EXPECT_LE(disturbed, 1u) << "of " << stayed << " that stayed, disturbed:" << which;
}

}  // namespace
}  // namespace rescan::pipeline
