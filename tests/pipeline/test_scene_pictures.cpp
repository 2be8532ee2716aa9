// A scene run leaves its pictures by default: per step input, predicted, truth, errors, model (and changes
// after step 0), and the contact sheet last. Needs a Vulkan device (lavapipe here).
#include <gtest/gtest.h>

#include <filesystem>

#include "engine/gpu/context.h"
#include "engine/pipeline/scene_run.h"
#include "engine/store/dataset.h"
#include "engine/synth/dataset_writer.h"
#include "tests/support/fixtures.h"
#include "tests/support/gpu_context.h"

namespace rescan::pipeline {
namespace {

namespace stdfs = std::filesystem;

TEST(ScenePictures, EveryStepAndTheContactSheet) {
  RESCAN_SKIP_UNLESS_VULKAN(fixtures::sharedContext(), "no Vulkan device on this machine");
  const stdfs::path dir = fixtures::freshDir();
  synth::writeDataset({.out = dir / "data", .preset = synth::Preset::kTiny, .seed = 2});
  const store::Dataset ds = store::openDataset(dir / "data");
  const store::Scene& scene = ds.scenes.at(0);
  SceneRunParams p;
  p.until_step = 1;
  p.picture_width = 320;
  p.picture_height = 240;
  const SceneRunResult r = runScene(scene, ds.classes, dir / "out", nullptr, p);
  ASSERT_FALSE(r.pictures.empty());
  EXPECT_EQ(r.pictures.back(), dir / "out" / scene.name / (scene.name + "_sheet.png"));
  EXPECT_GE(r.pictures.size(), 5u * 2u + 1u);  // steps 0 and 1
  for (const auto& f : r.pictures) EXPECT_GT(stdfs::file_size(f), 1000u) << f;
}

}  // namespace
}  // namespace rescan::pipeline
