// Per-step pictures and the scene contact sheet on a small segmented room with a two-step model.
#include "render/step_pictures.h"

#include <gtest/gtest.h>

#include <memory>

#include "engine/core/error.h"
#include "engine/gpu/context.h"
#include "render/png.h"
#include "tests/support/fixtures.h"
#include "tests/support/gpu_context.h"

namespace rescan::render {
namespace {

// Model: one object per instance of the room (geometry in the object frame = the points themselves at
// identity), step 0 places all; step 1 moves the table (uid 5) by 1 m, removes chair 7, adds nothing.
TemporalModel roomModel(const PointCloud& room) {
  TemporalModel m;
  for (std::int32_t uid = 0; uid <= 7; ++uid) {
    ObjectModel o;
    o.uid = uid;
    std::vector<std::uint32_t> idx;
    for (std::size_t i = 0; i < room.size(); ++i)
      if (room.instance_id[i] == uid) idx.push_back(static_cast<std::uint32_t>(i));
    o.geometry = subset(room, idx);
    o.class_id = o.geometry.class_id.empty() ? 0 : o.geometry.class_id[0];
    o.geometry.class_id.clear();
    o.geometry.instance_id.clear();
    m.objects.push_back(std::move(o));
  }
  Arrangement a0, a1;
  a0.step = 0;
  a1.step = 1;
  for (std::int32_t uid = 0; uid <= 7; ++uid) {
    a0.placements.push_back({uid, Pose::identity(), 1.0});
    if (uid == 7) continue;
    a1.placements.push_back({uid, uid == 5 ? Pose::floor(1.0, 0.0, 0.0) : Pose::identity(), 1.0});
  }
  m.arrangements = {a0, a1};
  m.validate();
  return m;
}

TEST(StepPictures, PlacedModelMapsGeometryAndLabels) {
  const PointCloud room = fixtures::segmentedRoom(0.1f);
  const TemporalModel m = roomModel(room);
  const PointCloud p = placedModel(m, m.arrangements[1]);
  std::size_t table = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (p.instance_id[i] == 5) {
      ++table;
      EXPECT_EQ(p.class_id[i], 7);
    } else {
      EXPECT_NE(p.instance_id[i], 7);  // removed chair
    }
  EXPECT_GT(table, 0u);
  Arrangement bad;
  bad.placements = {{42, Pose::identity(), 1.0}};
  EXPECT_THROW(placedModel(m, bad), InvalidArgument);
}

// The changes picture's content: the table (uid 5, moved 1 m) at its new place in the moved colour and at
// its old one faded, the removed chair where it was; one arrow, 1 m long on the floor, drawn on a picture.
TEST(StepPictures, ChangesShowTheOldPlaceFadedAndAnArrowToTheNew) {
  const PointCloud room = fixtures::segmentedRoom(0.1f);
  const TemporalModel m = roomModel(room);
  const ChangesScene scene = changesScene(m, m.arrangements[1]);
  ASSERT_EQ(scene.cloud.size(), scene.colors.size());
  std::size_t table = 0, ghost = 0, chair = 0;
  for (std::size_t i = 0; i < scene.cloud.size(); ++i) {
    if (scene.cloud.instance_id[i] == 5 && scene.colors[i] == changeColor(ChangeKind::kMoved)) ++table;
    if (scene.cloud.instance_id[i] == 5 && scene.colors[i] == movedGhostColor()) ++ghost;
    if (scene.cloud.instance_id[i] == 7) chair += scene.colors[i] == changeColor(ChangeKind::kRemoved);
  }
  EXPECT_GT(table, 0u);
  EXPECT_EQ(ghost, table) << "the old place shows the whole object";
  EXPECT_GT(chair, 0u);
  ASSERT_EQ(scene.arrows.size(), 1u);
  EXPECT_NEAR(scene.arrows[0].distance, 1.0, 1e-9);
  EXPECT_NEAR(scene.arrows[0].to.x() - scene.arrows[0].from.x(), 1.0f, 1e-5f);
  // Changes within the tolerance the step records use (3 cm) are not drawn moved.
  TemporalModel still = m;
  for (Placement& p : still.arrangements[1].placements)
    if (p.uid == 5) p.pose = Pose::floor(0.02, 0.0, 0.0);
  EXPECT_TRUE(changesScene(still, still.arrangements[1]).arrows.empty());

  const Camera cam = topDownCamera(robustBounds(scene.cloud.positions), 200, 150);
  Image im = makeImage(200, 150);
  drawMoveArrows(im, cam, scene.arrows);
  const Vec3f mid = cam.project(0.5f * (scene.arrows[0].from + scene.arrows[0].to));
  EXPECT_LT(countPixels(im, {255, 255, 255}), static_cast<std::size_t>(200 * 150)) << "nothing drawn";
  EXPECT_NE(im.at(static_cast<int>(mid.x()), static_cast<int>(mid.y())), (Rgb{255, 255, 255})) << "no line through the middle";
}

TEST(StepPictures, AllPicturesOfAStepAndTheSheet) {
  const auto ctx = gpu::openContext(gpu::DeviceKind::kAuto);
  RESCAN_SKIP_UNLESS_VULKAN(ctx && ctx->supportsGraphics(), "no Vulkan device with graphics");
  OffscreenRenderer renderer(*ctx);
  const PointCloud room = fixtures::segmentedRoom(0.04f);
  const TemporalModel model = roomModel(room);
  // Prediction for step 1: the table's points mislabelled as chair 6 (wrong instance and class).
  PointCloud pred = room;
  for (std::size_t i = 0; i < pred.size(); ++i)
    if (pred.instance_id[i] == 5) pred.instance_id[i] = 6, pred.class_id[i] = 5;
  StepPicturesParams params;
  params.render.width = 240;
  params.render.height = 180;
  params.render.shade = false;
  params.camera.cut_ceiling = false;
  params.dim_static = false;
  StepInput in;
  in.step = 1;
  in.prediction = &pred;
  in.ground_truth = &room;
  in.model = &model;
  const StepPictures s = renderStepPictures(renderer, in, params);
  ASSERT_EQ(s.images.size(), static_cast<std::size_t>(kStepPictureCount));
  for (const Image& im : s.images) {
    ASSERT_FALSE(im.empty());
    EXPECT_EQ(im.width, 240);
  }
  EXPECT_GT(s.errors.wrong_class, 0u);
  EXPECT_GT(s.errors.correct, s.errors.wrong_class);
  EXPECT_TRUE(fixtures::contains(s.caption, "point acc"));
  const auto img = [&](StepPicture k) -> const Image& { return s.images[static_cast<std::size_t>(k)]; };
  EXPECT_GT(countPixels(img(StepPicture::kErrors), errorColor(ErrorKind::kWrongClass)), 20u);
  EXPECT_GT(countPixels(img(StepPicture::kGroundTruth), instanceColor(5)), 20u);
  EXPECT_EQ(countPixels(img(StepPicture::kPredicted), instanceColor(5)), 0u);
  EXPECT_GT(countPixels(img(StepPicture::kChanges), changeColor(ChangeKind::kMoved)), 20u);
  EXPECT_GT(countPixels(img(StepPicture::kChanges), changeColor(ChangeKind::kRemoved)), 5u);
  EXPECT_GT(countPixels(img(StepPicture::kChanges), movedGhostColor()), 20u) << "the moved table's old place";
  EXPECT_EQ(countPixels(img(StepPicture::kChanges), changeColor(ChangeKind::kNew)), 0u);

  // Same input, same pictures.
  const StepPictures again = renderStepPictures(renderer, in, params);
  EXPECT_EQ(again.images, s.images);

  // Without ground truth and model: only the input and predicted pictures.
  StepInput bare;
  bare.step = 0;
  bare.prediction = &room;
  const StepPictures s0 = renderStepPictures(renderer, bare, params);
  EXPECT_FALSE(s0.images[0].empty());
  EXPECT_FALSE(s0.images[1].empty());
  for (int k = 2; k < kStepPictureCount; ++k) EXPECT_TRUE(s0.images[static_cast<std::size_t>(k)].empty()) << k;

  const auto dir = fixtures::freshDir();
  const auto files = writeStepPictures(s, dir, "room_");
  ASSERT_EQ(files.size(), 6u);
  EXPECT_EQ(files[3].filename(), "room_step1_errors.png");
  EXPECT_EQ(readPng(files[0]).width, 240);
  const std::vector<StepPictures> steps = {s0, s};
  writeSceneContactSheet(steps, dir / "sheet.png", "room");
  const Image sheet = readPng(dir / "sheet.png");
  EXPECT_GT(sheet.width, 6 * 300);
  // Without ground truth in any row (`rescan track`) the truth and errors columns are left out.
  const std::vector<StepPictures> bare_steps = {s0};
  writeSceneContactSheet(bare_steps, dir / "bare.png", "room");
  EXPECT_LT(readPng(dir / "bare.png").width, sheet.width / 2);

  StepInput none;
  EXPECT_THROW(renderStepPictures(renderer, none, params), InvalidArgument);
  PointCloud short_gt = room;
  short_gt.positions.pop_back();
  short_gt.class_id.pop_back();
  short_gt.instance_id.pop_back();
  short_gt.normals.clear();
  short_gt.colors.clear();
  short_gt.radius.clear();
  in.ground_truth = &short_gt;
  EXPECT_THROW(renderStepPictures(renderer, in, params), InvalidArgument);
}

}  // namespace
}  // namespace rescan::render
