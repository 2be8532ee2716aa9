// One inductive step (pipeline::runStep) on a still tiny room scanned again (nothing moved; another path,
// other noise): an object the previous scan did not show, kept where it was, keeps its pose exactly (the
// fusion refines only the poses of objects that moved), so its yaw cannot drift into a reported turn.
#include <gtest/gtest.h>

#include <filesystem>

#include "engine/io/ply.h"
#include "engine/pipeline/scene_run.h"
#include "engine/store/dataset.h"
#include "engine/store/init_model.h"
#include "engine/synth/dataset_writer.h"
#include "tests/support/fixtures.h"

namespace rescan::pipeline {
namespace {

TEST(Step, AnObjectThePreviousScanDidNotShowKeepsItsPoseExactly) {
  const std::filesystem::path root = fixtures::freshDir("step_unseen_before");
  synth::writeDataset({.out = root, .preset = synth::Preset::kTiny, .seed = 1, .scenes = 1, .steps = 2, .still = true});
  const store::Dataset ds = store::openDataset(root);
  const PointCloud first = io::readPointCloud(ds.scenes.at(0).steps.at(0).ply.string(), {.require_labels = true});
  const PointCloud again = io::readPointCloud(ds.scenes.at(0).steps.at(1).ply.string());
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

}  // namespace
}  // namespace rescan::pipeline
