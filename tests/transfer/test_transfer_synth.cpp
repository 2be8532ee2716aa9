// Transfer + smoothing + model update on the synthetic tiny preset, with the arrangement built from the
// true motion: unmoved objects keep their labels (at least as well as the no-motion baseline would),
// moved objects are found where they went, and the updated model is valid and composes.
#include <gtest/gtest.h>

#include <cstdio>
#include <set>

#include "engine/store/init_model.h"
#include "engine/synth/dataset_writer.h"
#include "engine/synth/scanner.h"
#include "engine/synth/scene.h"
#include "engine/transfer/model_update.h"
#include "engine/transfer/smoothing.h"
#include "engine/transfer/transfer.h"

namespace rescan::transfer {
namespace {

TEST(TransferOnSynth, UnmovedKeepTheirLabelsMovedAreFoundModelUpdates) {
  const synth::SyntheticScene scene = synth::generateScene(synth::presetSceneParams(synth::Preset::kTiny, 0), 5, "tiny");
  const synth::ScanParams sp = synth::presetScanParams(synth::Preset::kTiny);
  const PointCloud s0 = synth::scanScene(scene, 0, sp, 5).cloud;
  const PointCloud s1 = synth::scanScene(scene, 1, sp, 5).cloud;
  const TemporalModel m0 = store::initModel(s0, "s0").model;

  // The arrangement of step 1 from the true motion: placement_1 = (T1 T0^-1) placement_0.
  Arrangement a1{1, "s1", {}};
  std::set<std::int32_t> moved;
  for (const auto& o : m0.objects) {
    if (m0.isStatic(o)) continue;
    const synth::ObjectState* t0 = scene.steps[0].find(o.uid);
    const synth::ObjectState* t1 = scene.steps[1].find(o.uid);
    if (!t0 || !t1) continue;
    const Placement* p0 = m0.arrangements[0].find(o.uid);
    a1.placements.push_back({o.uid, t1->pose * t0->pose.inverse() * p0->pose, 1.0});
    if (t1->pose.distanceTo(t0->pose) > 0.01 || t1->pose.rotationAngleTo(t0->pose) > 0.02) moved.insert(o.uid);
  }
  ASSERT_FALSE(moved.empty());

  const TransferResult tr = transferLabels(s1, m0, a1);
  const SmoothResult sm = smoothLabels(s1, tr.instance_id, tr.confidence);
  EXPECT_LE(sm.energy_after, sm.energy_before);
  const std::vector<std::int32_t> cls = classesOf(m0, sm.labels);

  std::size_t still = 0, still_right = 0, mov = 0, mov_right = 0, mov_wrong = 0, raw_still_right = 0;
  for (std::size_t i = 0; i < s1.size(); ++i) {
    const std::int32_t g = s1.instance_id[i];
    if (g == kNoInstance || !m0.find(g)) continue;  // new objects: no model to transfer from
    if (moved.count(g)) {
      ++mov;
      mov_right += sm.labels[i] == g;
      mov_wrong += sm.labels[i] != g && sm.labels[i] != kNoInstance;
    } else {
      ++still;
      still_right += sm.labels[i] == g && cls[i] == s1.class_id[i];
      raw_still_right += tr.instance_id[i] == g;
    }
  }
  ASSERT_GT(still, 1000u);
  ASSERT_GT(mov, 100u);
  const double still_acc = double(still_right) / double(still), mov_acc = double(mov_right) / double(mov);
  std::printf("unmoved: %.4f right after smoothing (%.4f before); moved: %.4f right; %zu points, %zu changed by smoothing\n",
              still_acc, double(raw_still_right) / double(still), mov_acc, s1.size(), sm.changed);
  // Unmoved objects and static structure (walls and floor newly seen included, by the static fill).
  EXPECT_GE(still_acc, 0.98);
  // Moved objects: the model comes from one partial scan, so surfaces first seen at the new place have no
  // model point to copy from and stay unlabelled; hardly any point takes another object's label.
  EXPECT_GE(mov_acc, 0.75);
  EXPECT_LE(double(mov_wrong), 0.05 * double(mov));

  // The model update with the final labels.
  PointCloud labelled = s1;
  labelled.instance_id = sm.labels;
  labelled.class_id = cls;
  const UpdateResult up = updateModel(m0, labelled, a1);
  EXPECT_EQ(up.model.arrangements.size(), 2u);
  EXPECT_NO_THROW(up.model.validate());
  for (const auto& st : up.objects) EXPECT_GT(st.points_after, 0u) << st.uid;
  const PointCloud completion = composeModel(up.model, 1);
  EXPECT_GT(completion.size(), s1.size() / 4);
}

}  // namespace
}  // namespace rescan::transfer
