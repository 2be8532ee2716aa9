// The no-motion baseline on `rescan synth --preset tiny`: right on what never moved, wrong where things moved.
#include <gtest/gtest.h>

#include <set>

#include "engine/eval/baseline.h"
#include "engine/eval/evaluate.h"
#include "engine/store/dataset.h"
#include "engine/synth/dataset_writer.h"
#include "tests/support/fixtures.h"

namespace rescan::eval {
namespace {

TEST(BaselineOnSynth, RightWhereNothingMovedWrongWhereObjectsMoved) {
  const auto dir = fixtures::freshDir();
  synth::DatasetParams dp;
  dp.out = dir / "data";
  dp.preset = synth::Preset::kTiny;
  dp.seed = 3;
  synth::writeDataset(dp);
  runStaticBaseline(dir / "data", dir / "pred");

  const store::Dataset ds = store::openDataset(dir / "data");
  ASSERT_EQ(ds.scenes.size(), 1u);
  const store::Scene& scene = ds.scenes[0];
  ASSERT_TRUE(scene.truth.has_value());
  const auto changed = loadChangedSince0(*scene.truth);
  const LoadedStep s0 = loadStep(scene, scene.steps[0], dir / "data" / scene.name / "gt_segmentation", nullptr);
  const std::set<std::int32_t> at_t0(s0.gt.instance_id.begin(), s0.gt.instance_id.end());

  // Step 1 is predicted from the ground truth of step 0 alone.
  const LoadedStep s1 = loadStep(scene, scene.steps[1], dir / "pred", &changed);
  ASSERT_TRUE(s1.changed.has_value());
  const std::set<std::int32_t> moved(s1.changed->begin(), s1.changed->end());
  ASSERT_FALSE(moved.empty()) << "the tiny preset moves objects between steps 0 and 1";

  std::size_t still = 0, still_labelled = 0, still_right = 0, moved_points = 0, moved_right = 0;
  for (std::size_t i = 0; i < s1.gt.size(); ++i) {
    const std::int32_t g = s1.gt.instance_id[i], p = s1.pred.instance_id[i];
    if (g == kNoInstance || !at_t0.count(g)) continue;  // new objects: the baseline cannot know them
    if (moved.count(g)) {
      ++moved_points;
      moved_right += (p == g);
    } else {
      ++still;
      if (p != kNoInstance) {
        ++still_labelled;
        still_right += (p == g && s1.pred.class_id[i] == s1.gt.class_id[i]);
      }
    }
  }
  ASSERT_GT(still, 1000u);
  ASSERT_GT(moved_points, 100u);
  // Unmoved structure and furniture: nearly every point the baseline labels is right (errors only where
  // two objects touch within the 5 cm copy radius), and most points get a label (full-room rescans).
  EXPECT_GE(static_cast<double>(still_right), 0.97 * static_cast<double>(still_labelled));
  EXPECT_GE(static_cast<double>(still_labelled), 0.85 * static_cast<double>(still));
  // Moved objects: the baseline keeps their old place, so most of their new points get another label.
  EXPECT_LE(static_cast<double>(moved_right), 0.5 * static_cast<double>(moved_points));
}

}  // namespace
}  // namespace rescan::eval
