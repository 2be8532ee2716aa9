// The no-motion baseline (engine/eval/baseline.h) on constructed scenes: exact where nothing moved,
// wrong where an object moved, chained from its own previous prediction.
#include <gtest/gtest.h>

#include "engine/core/error.h"
#include "engine/eval/baseline.h"
#include "tests/eval/eval_fixtures.h"
#include "tests/support/fixtures.h"

namespace rescan::eval {
namespace {

namespace stdfs = std::filesystem;
constexpr std::int32_t N = kNoInstance;

PointCloud floorGrid() {
  PointCloud c;
  for (int i = 0; i <= 80; ++i)
    for (int j = 0; j <= 80; ++j) {
      c.positions.emplace_back(0.05f * static_cast<float>(i), 0.f, 0.05f * static_cast<float>(j));
      c.normals.emplace_back(0.f, 1.f, 0.f);
    }
  c.class_id.assign(c.size(), 2);
  c.instance_id.assign(c.size(), 1);
  return c;
}

// A room: floor (2,1); chair A (5,6) with its lower-left corner at (ax, az); chair B (5,7); table (7,5).
// Furniture floats 10 cm above the floor so no object point is within 5 cm of a floor point.
PointCloud room(float ax, float az, std::int32_t table_class = 7) {
  PointCloud c = floorGrid();
  c = concatenate(c, fixtures::boxSurface({ax, 0.1f, az}, {ax + 0.4f, 0.6f, az + 0.4f}, 0.05f, 5, 6));
  c = concatenate(c, fixtures::boxSurface({2.5f, 0.1f, 2.5f}, {2.9f, 0.6f, 2.9f}, 0.05f, 5, 7));
  c = concatenate(c, fixtures::boxSurface({1.5f, 0.1f, 3.0f}, {2.3f, 0.8f, 3.6f}, 0.05f, table_class, 5));
  return c;
}

std::size_t countInstance(const PointCloud& c, std::int32_t inst) {
  return static_cast<std::size_t>(std::count(c.instance_id.begin(), c.instance_id.end(), inst));
}

TEST(Baseline, NearestWithinMaxDist) {
  PointCloud prev;
  prev.positions = {{0.f, 0.f, 0.f}, {1.f, 0.f, 0.f}};
  prev.class_id = {5, 7};
  prev.instance_id = {3, N};
  PointCloud next;
  // 4 cm from point 0 -> (5,3); 6 cm from point 0 -> nothing; 2 cm from point 1 -> (7, none);
  // a non-finite point stays unlabelled.
  next.positions = {
      {0.04f, 0.f, 0.f}, {0.f, 0.06f, 0.f}, {0.98f, 0.f, 0.f}, {std::numeric_limits<float>::quiet_NaN(), 0.f, 0.f}};
  const PointLabels l = staticBaseline(prev, next);
  EXPECT_EQ(l.class_id, (std::vector<std::int32_t>{5, 0, 7, 0}));
  EXPECT_EQ(l.instance_id, (std::vector<std::int32_t>{3, N, N, N}));
  // A larger radius reaches the second point.
  EXPECT_EQ(staticBaseline(prev, next, {0.07f}).instance_id[1], 3);
}

TEST(Baseline, RejectsBadInput) {
  PointCloud prev;
  prev.positions = {{0.f, 0.f, 0.f}};
  PointCloud next = prev;
  EXPECT_THROW(staticBaseline(prev, next), InvalidArgument);  // no labels
  prev.class_id = {1};
  prev.instance_id = {0};
  EXPECT_THROW(staticBaseline(prev, next, {0.f}), InvalidArgument);
  EXPECT_THROW(staticBaseline(prev, next, {-1.f}), InvalidArgument);
  // An empty previous scan labels nothing.
  EXPECT_EQ(
      staticBaseline(
          PointCloud{.positions = {}, .normals = {}, .colors = {}, .radius = {}, .class_id = {}, .instance_id = {}},
          next)
          .class_id,
      (std::vector<std::int32_t>{0}));
}

TEST(Baseline, PerfectOnUnmovedObjectsWrongOnTheMovedOne) {
  const PointCloud s0 = room(0.5f, 0.5f), s1 = room(3.0f, 0.5f);  // chair A moved 2.5 m
  const PointLabels l = staticBaseline(s0, s1);
  std::vector<StepCounts> steps = {countStep(
      {s1.class_id, s1.instance_id, l.class_id, l.instance_id, nullptr, std::vector<std::int32_t>{6}}, "r", 1)};
  const ScopeResult r = computeScope(steps);
  // Floor, chair B and table keep every point: IoU 1 each. Chair A's new place is > 5 cm from any old
  // point: unlabelled, IoU 0. Mean (1 + 1 + 1 + 0) / 4 = 0.75; moved-object metric (A only) 0.
  for (const auto& i : steps[0].instances) EXPECT_EQ(i.iou, i.instance == 6 ? 0.0 : 1.0) << i.instance;
  EXPECT_NEAR(r.instance_transfer.mean, 0.75, 1e-12);
  EXPECT_NEAR(r.instance_transfer.moved_mean, 0.0, 1e-12);
  // Semantic Label: chairs A and B have equally many points; B right, A missed: chair IoU 0.5, floor and
  // table 1 -> mean 2.5 / 3.
  EXPECT_NEAR(r.variants[0].semantic_label.mean_iou, 2.5 / 3.0, 1e-12);
}

TEST(Baseline, RunOnDatasetChainsItsOwnPredictions) {
  const auto dir = fixtures::freshDir();
  const auto root = dir / "data", out = dir / "baseline";
  // Step 0: A at its place. Step 1: A moved away; the GT relabels the table as a desk (14), which the
  // baseline must not see. Step 2: A back at its step-0 place.
  testing::writeDataset(root, {{"r", {room(0.5f, 0.5f), room(3.0f, 0.5f, 14), room(0.5f, 0.5f)}, {}, std::nullopt}});
  BaselineRunParams p;
  std::vector<std::string> progress;
  p.progress = [&](const std::string& s) { progress.push_back(s); };
  const BaselineSummary sum = runStaticBaseline(root, out, p);
  EXPECT_EQ(sum.scenes, 1u);
  EXPECT_EQ(sum.files, 3u);
  EXPECT_EQ(progress.size(), 2u);

  // Step 0 is a copy of the GT.
  const PointCloud p0 = io::readPointCloud((out / "r_0.ply").string());
  EXPECT_EQ(p0.instance_id, room(0.5f, 0.5f).instance_id);
  // Step 1: the points of GT scan 1 in order, chair A unlabelled, the table still class 7 (from step 0).
  const PointCloud g1 = room(3.0f, 0.5f, 14);
  const PointCloud p1 = io::readPointCloud((out / "r_1.ply").string());
  ASSERT_EQ(p1.size(), g1.size());
  EXPECT_EQ(p1.positions, g1.positions);
  EXPECT_EQ(countInstance(p1, 6), 0u);
  for (std::size_t i = 0; i < g1.size(); ++i) {
    if (g1.instance_id[i] == 5) {
      EXPECT_EQ(p1.class_id[i], 7) << i;
    }
  }
  // Step 2 comes from the step-1 prediction, in which nothing stood at A's old place: A stays unlabelled
  // although it is back where step 0 had it.
  const PointCloud p2 = io::readPointCloud((out / "r_2.ply").string());
  EXPECT_EQ(countInstance(p2, 6), 0u);
  EXPECT_EQ(countInstance(p2, 7), countInstance(room(0.5f, 0.5f), 7));

  // The output folder is a valid prediction folder for evaluateDataset.
  const EvalReport r = evaluateDataset(root, out);
  EXPECT_EQ(r.overall.scans, 2u);
  EXPECT_NEAR(r.overall.instance_transfer.mean, 0.75, 1e-12);

  BaselineRunParams no0;
  no0.write_step0 = false;
  const auto out2 = dir / "baseline2";
  EXPECT_EQ(runStaticBaseline(root, out2, no0).files, 2u);
  EXPECT_FALSE(stdfs::exists(out2 / "r_0.ply"));
}

}  // namespace
}  // namespace rescan::eval
