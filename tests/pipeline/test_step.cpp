// One inductive step (pipeline::runStep) on a still tiny room scanned again (nothing moved; another path,
// other noise): an object the previous scan did not show, kept where it was, keeps its pose exactly (the
// fusion refines only the poses of objects that moved), so its yaw cannot drift into a reported turn; and an
// object the model does not know is reported appeared where the previous scan showed the floor it stands
// on, and seen where the previous scan did not look. A piece of clutter is judged by its surface area, not
// its point count: the same piece at 1 cm and at 2.5 cm spacing is too small for a new object at both.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <set>

#include "engine/core/error.h"
#include "engine/io/ply.h"
#include "engine/pipeline/scene_run.h"
#include "engine/store/dataset.h"
#include "engine/store/init_model.h"
#include "engine/synth/dataset_writer.h"
#include "tests/support/fixtures.h"

namespace rescan::pipeline {
namespace {

// The still tiny room of seed 1, scanned twice: the labelled first scan and the second.
struct StillScans {
  PointCloud first, again;
};
StillScans stillScans(const char* tag) {
  const std::filesystem::path root = fixtures::freshDir(tag);
  synth::writeDataset({.out = root, .preset = synth::Preset::kTiny, .seed = 1, .scenes = 1, .steps = 2, .still = true});
  const store::Dataset ds = store::openDataset(root);
  return {io::readPointCloud(ds.scenes.at(0).steps.at(0).ply.string(), {.require_labels = true}),
          io::readPointCloud(ds.scenes.at(0).steps.at(1).ply.string())};
}

TEST(Step, AnObjectThePreviousScanDidNotShowKeepsItsPoseExactly) {
  const auto [first, again] = stillScans("step_unseen_before");
  const TemporalModel model = store::initModel(first, "step0").model;
  // The dynamic objects of the first scan; the previous scan given to the step lacks every point of each in
  // turn (as a scan that did not see it).
  std::vector<std::int32_t> dynamic;
  for (const ObjectModel& o : model.objects)
    if (!model.isStatic(o) && o.geometry.size() >= 200) dynamic.push_back(o.uid);
  ASSERT_GE(dynamic.size(), 3u);
  dynamic.resize(3);
  StepParams params;
  params.arrange.iterations = 2000;  // the objects stand where they stood; the passes keep them there
  for (const std::int32_t uid : dynamic) {
    std::vector<std::uint32_t> keep;
    for (std::uint32_t i = 0; i < first.size(); ++i)
      if (first.instance_id[i] != uid) keep.push_back(i);
    const PointCloud previous = subset(first, keep);
    StepInput in{.model = &model, .scan = &again, .previous_scan = &previous, .scan_name = "again"};
    const StepResult r = runStepOnDistinctPoints(in, nullptr, params);
    const Placement* before = model.arrangements.back().find(uid);
    const Placement* after = r.arrangement.find(uid);
    ASSERT_NE(after, nullptr) << "uid " << uid;
    EXPECT_TRUE(after->pose.isApprox(before->pose, 1e-12)) << "uid " << uid << " moved by " << after->pose.distanceTo(before->pose)
                                                           << " m, turned by " << after->pose.rotationAngleTo(before->pose) << " rad";
  }
}

TEST(Step, ANewObjectAppearedOnlyWhereThePreviousScanLooked) {
  const auto [first, again] = stillScans("step_seen_or_appeared");
  TemporalModel model = store::initModel(first, "step0").model;
  // The largest dynamic object, taken out of the model: at this step it is an object the model never had.
  std::int32_t uid = -1;
  std::size_t most = 0;
  for (const ObjectModel& o : model.objects)
    if (!model.isStatic(o) && o.geometry.size() > most) most = o.geometry.size(), uid = o.uid;
  ASSERT_GE(most, 400u);
  std::erase_if(model.objects, [&](const ObjectModel& o) { return o.uid == uid; });
  for (Arrangement& a : model.arrangements) std::erase_if(a.placements, [&](const Placement& p) { return p.uid == uid; });
  // Its floor footprint, grown by 10 cm.
  Aabb box;
  for (std::size_t i = 0; i < first.size(); ++i)
    if (first.instance_id[i] == uid) box.extend(first.positions[i]);
  box.min -= Vec3f(0.1f, 0.f, 0.1f);
  box.max += Vec3f(0.1f, 0.f, 0.1f);
  const auto inFootprint = [&](const Vec3f& p) { return p.x() >= box.min.x() && p.x() <= box.max.x() && p.z() >= box.min.z() && p.z() <= box.max.z(); };
  StepParams params;
  params.arrange.iterations = 2000;
  // The kind the step reports for the new object its points become (the object holding most of them).
  const auto newObjectKind = [&](bool previous_saw_the_floor) {
    std::vector<std::uint32_t> keep;
    for (std::uint32_t i = 0; i < first.size(); ++i)
      if (first.instance_id[i] != uid && (previous_saw_the_floor || !inFootprint(first.positions[i]))) keep.push_back(i);
    const PointCloud previous = subset(first, keep);
    StepInput in{.model = &model, .scan = &again, .previous_scan = &previous, .scan_name = "again"};
    const StepResult r = runStepOnDistinctPoints(in, nullptr, params);
    std::map<std::int32_t, std::size_t> votes;
    for (std::size_t i = 0; i < again.size(); ++i)
      if (again.instance_id[i] == uid && r.segmented.instance_id[i] != kNoInstance) ++votes[r.segmented.instance_id[i]];
    const auto best = std::max_element(votes.begin(), votes.end(), [](const auto& a, const auto& b) { return a.second < b.second; });
    EXPECT_NE(best, votes.end()) << "the new object's points are unlabelled";
    if (best == votes.end()) return ChangeKind::kUnchanged;
    const auto c = std::find_if(r.changes.begin(), r.changes.end(), [&](const ObjectChange& ch) { return ch.uid == best->first; });
    EXPECT_NE(c, r.changes.end()) << "uid " << best->first << " is not in the change report";
    if (c == r.changes.end()) return ChangeKind::kUnchanged;
    EXPECT_FALSE(c->from.has_value());
    EXPECT_TRUE(c->to.has_value());
    return c->kind;
  };
  EXPECT_EQ(changeKindName(newObjectKind(true)), "appeared");
  EXPECT_EQ(changeKindName(newObjectKind(false)), "seen");
}

// A 3 m square floor (class 2, instance 4) with a table (class 7, instance 5), every `spacing` metres; with
// `clutter` (metres, the sides of a box: x, height, z) also an unannotated box beside the table.
PointCloud tableRoom(float spacing, const Vec3f& clutter = Vec3f::Zero()) {
  PointCloud room = fixtures::floorGrid(1.5f, spacing);
  room.class_id.assign(room.size(), 2);
  room.instance_id.assign(room.size(), 4);
  room = concatenate(room, fixtures::boxSurface({-0.6f, 0.f, -0.4f}, {0.4f, 0.7f, 0.4f}, spacing, 7, 5));
  if (clutter.minCoeff() > 0.f)
    room = concatenate(room, fixtures::boxSurface({0.6f, 0.f, 0.6f}, Vec3f(0.6f, 0.f, 0.6f) + clutter, spacing, 0, kNoInstance));
  return room;
}

TEST(Step, ASmallPieceOfClutterIsNoNewObjectAtAnyDensity) {
  // The uids the step gives the clutter's points that the model does not have (new objects).
  const auto newUidsOnClutter = [](float spacing, const Vec3f& clutter) {
    const PointCloud first = tableRoom(spacing);
    const TemporalModel model = store::initModel(first, "step0").model;
    const PointCloud again = tableRoom(spacing, clutter);
    StepParams params;
    params.arrange.iterations = 2000;
    params.registration.enabled = false;  // no walls to register by; the scans share a frame
    StepInput in{.model = &model, .scan = &again, .previous_scan = &first, .scan_name = "again"};
    const StepResult r = runStep(in, nullptr, params);
    std::set<std::int32_t> fresh;
    for (std::size_t i = first.size(); i < again.size(); ++i)
      if (r.segmented.instance_id[i] != kNoInstance && !model.find(r.segmented.instance_id[i])) fresh.insert(r.segmented.instance_id[i]);
    return fresh.size();
  };
  // 0.12 m2 of surface: about 190 points at 2.5 cm, under the 300 a new object needs there, and 1150 at 1 cm
  const Vec3f small(0.16f, 0.10f, 0.16f);
  EXPECT_EQ(newUidsOnClutter(0.025f, small), 0u);
  EXPECT_EQ(newUidsOnClutter(0.01f, small), 0u);
  // 1 m2: a new object at both
  const Vec3f large(0.5f, 0.3f, 0.4f);
  EXPECT_EQ(newUidsOnClutter(0.025f, large), 1u);
  EXPECT_EQ(newUidsOnClutter(0.01f, large), 1u);
}

}  // namespace
}  // namespace rescan::pipeline
