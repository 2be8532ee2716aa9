// Dataset-level evaluation (engine/eval/evaluate.h): file layout, errors naming the file, and agreement
// with the in-memory metrics.
#include <gtest/gtest.h>

#include "engine/core/error.h"
#include "engine/eval/evaluate.h"
#include "tests/eval/eval_fixtures.h"
#include "tests/support/fixtures.h"

namespace rescan::eval {
namespace {

namespace stdfs = std::filesystem;
using fixtures::contains;
using fixtures::ioErrorOf;
using fixtures::startsWith;
using testing::Part;
constexpr std::int32_t N = kNoInstance;

PointCloud sceneAGt() { return testing::lineCloud({{150, 5, 6}, {150, 5, 7}, {200, 2, 1}, {20, 0, N}}); }
PointCloud sceneBGt() { return testing::lineCloud({{300, 7, 5}, {120, 5, 6}}); }

std::vector<std::int32_t> concat(std::initializer_list<std::pair<std::size_t, std::int32_t>> runs) {
  std::vector<std::int32_t> v;
  for (auto [n, x] : runs) v.insert(v.end(), n, x);
  return v;
}

// Scene A: step 1 swaps the two chairs (equivalence lines make that correct), step 2 is perfect.
// Scene B: step 1 labels the chair as the table. Predictions of A flat, of B nested in B/.
struct Fixture {
  stdfs::path root, pred;
  PointCloud a1, a2, b1;
};

Fixture makeFixture() {
  Fixture f;
  const auto dir = fixtures::freshDir();
  f.root = dir / "data";
  f.pred = dir / "pred";
  testing::SceneSpec a{
      "A", {sceneAGt(), sceneAGt(), sceneAGt()}, {{1, "6 | 7\n7 | 6\n"}}, testing::truthJson("A", {{}, {6, 7}, {}})};
  testing::SceneSpec b{"B", {sceneBGt(), sceneBGt()}, {}, std::nullopt};
  testing::writeDataset(f.root, {a, b});
  const PointCloud ga = sceneAGt(), gb = sceneBGt();
  f.a1 = testing::relabelled(ga, ga.class_id, concat({{150, 7}, {150, 6}, {200, 1}, {20, N}}));
  f.a2 = ga;
  f.b1 = testing::relabelled(gb, concat({{420, 7}}), concat({{420, 5}}));
  stdfs::create_directories(f.pred / "B");
  io::writePly((f.pred / "A_1.ply").string(), f.a1);
  io::writePly((f.pred / "A_2.ply").string(), f.a2);
  io::writePly((f.pred / "B" / "B_1.ply").string(), f.b1);
  return f;
}


TEST(Evaluate, DatasetMatchesInMemoryMetrics) {
  const Fixture f = makeFixture();
  const EvalReport r = evaluateDataset(f.root, f.pred);

  // The same steps counted in memory.
  store::Equivalences eq;
  eq.groups = {{6, {7}}, {7, {6}}};
  const PointCloud ga = sceneAGt(), gb = sceneBGt();
  std::vector<StepCounts> steps;
  steps.push_back(countStep(
      {ga.class_id, ga.instance_id, f.a1.class_id, f.a1.instance_id, &eq, std::vector<std::int32_t>{6, 7}}, "A", 1));
  steps.push_back(countStep(
      {ga.class_id, ga.instance_id, f.a2.class_id, f.a2.instance_id, nullptr, std::vector<std::int32_t>{}}, "A", 2));
  steps.push_back(
      countStep({gb.class_id, gb.instance_id, f.b1.class_id, f.b1.instance_id, nullptr, std::nullopt}, "B", 1));
  EXPECT_EQ(toJson(r), toJson(computeReport(steps)));

  // By hand: Instance Transfer A1 = 1 (swap undone by the equivalences), A2 = 1; B1: table TP 300,
  // FP 120 (the chair's points) -> 300/420 = 5/7, chair 0 -> scan mean 5/14.
  // Mean over the three scans (1 + 1 + 5/14) / 3 = 11/14. Moved: chairs 6 and 7 of A1, both 1.
  EXPECT_NEAR(r.overall.instance_transfer.mean, 11.0 / 14.0, 1e-12);
  EXPECT_NEAR(r.overall.instance_transfer.moved_mean, 1.0, 1e-12);
  EXPECT_EQ(r.overall.instance_transfer.moved_instances, 2u);
  EXPECT_EQ(r.overall.instance_transfer.scans_with_truth, 2u);
  EXPECT_EQ(r.overall.scans, 3u);
  ASSERT_EQ(r.scenes.size(), 2u);
  EXPECT_EQ(r.scenes[1].scene, "B");
  EXPECT_NEAR(r.scenes[1].instance_transfer.mean, 5.0 / 14.0, 1e-12);
}

// Two interchangeable chairs swap ids at step 1 (credited by the step's equivalence lines); at step 2
// chair 7 has left, and the remaining chair still carries id 7. Per step, nothing credits that; with the
// lines united over the sequence, the copy keeps its credit.
TEST(Evaluate, SequenceEquivalencesKeepACopysCreditAfterTheOtherLeft) {
  const auto dir = fixtures::freshDir();
  const PointCloud both = testing::lineCloud({{150, 5, 6}, {150, 5, 7}, {200, 2, 1}});
  const PointCloud one = testing::lineCloud({{150, 5, 6}, {200, 2, 1}});
  testing::writeDataset(dir / "data", {{"C", {both, both, one}, {{1, "6 | 7\n7 | 6\n"}}, std::nullopt}});
  stdfs::create_directories(dir / "pred");
  io::writePly((dir / "pred" / "C_1.ply").string(), testing::relabelled(both, both.class_id, concat({{150, 7}, {150, 6}, {200, 1}})));
  io::writePly((dir / "pred" / "C_2.ply").string(), testing::relabelled(one, one.class_id, concat({{150, 7}, {200, 1}})));

  const EvalReport per_step = evaluateDataset(dir / "data", dir / "pred");
  EXPECT_NEAR(per_step.overall.instance_transfer.mean, (1.0 + 0.5) / 2.0, 1e-12);  // step 2: chair 0, table 1
  EXPECT_FALSE(per_step.sequence_equivalences);
  EXPECT_NE(toJson(per_step).find("\"equivalences\": \"step\""), std::string::npos);

  DatasetEvalParams p;
  p.sequence_equivalences = true;
  const EvalReport united = evaluateDataset(dir / "data", dir / "pred", p);
  EXPECT_NEAR(united.overall.instance_transfer.mean, 1.0, 1e-12);
  EXPECT_TRUE(united.sequence_equivalences);
  EXPECT_NE(toJson(united).find("\"equivalences\": \"sequence\""), std::string::npos);
  // Semantic Label does not depend on instance ids.
  ASSERT_FALSE(united.overall.variants.empty());
  EXPECT_EQ(united.overall.variants[0].semantic_label.mean_iou, per_step.overall.variants[0].semantic_label.mean_iou);
}

TEST(Evaluate, SceneFilterAndUnknownScene) {
  const Fixture f = makeFixture();
  DatasetEvalParams p;
  p.scenes = {"B"};
  const EvalReport r = evaluateDataset(f.root, f.pred, p);
  EXPECT_EQ(r.overall.scans, 1u);
  EXPECT_NEAR(r.overall.instance_transfer.mean, 5.0 / 14.0, 1e-12);
  p.scenes = {"C"};
  EXPECT_THROW(evaluateDataset(f.root, f.pred, p), InvalidArgument);
}

TEST(Evaluate, ProgressIsReportedPerStep) {
  const Fixture f = makeFixture();
  DatasetEvalParams p;
  std::vector<std::string> lines;
  p.progress = [&](const std::string& s) { lines.push_back(s); };
  evaluateDataset(f.root, f.pred, p);
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_NE(lines[2].find("(3/3)"), std::string::npos);
}

TEST(Evaluate, MissingPredictionNamesTheFile) {
  const Fixture f = makeFixture();
  stdfs::remove(f.pred / "B" / "B_1.ply");
  const std::string msg = ioErrorOf([&] { evaluateDataset(f.root, f.pred); });
  EXPECT_NE(msg.find((f.pred / "B_1.ply").string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("missing prediction"), std::string::npos) << msg;
}

TEST(Evaluate, PointCountMismatchNamesTheFile) {
  const Fixture f = makeFixture();
  PointCloud shorter = f.a2;
  shorter.positions.pop_back();
  shorter.class_id.pop_back();
  shorter.instance_id.pop_back();
  io::writePly((f.pred / "A_2.ply").string(), shorter);
  const std::string msg = ioErrorOf([&] { evaluateDataset(f.root, f.pred); });
  EXPECT_NE(msg.find((f.pred / "A_2.ply").string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("519 points"), std::string::npos) << msg;
  EXPECT_NE(msg.find("520"), std::string::npos) << msg;
}

TEST(Evaluate, UnreadableOrUnlabelledPredictionNamesTheFile) {
  const Fixture f = makeFixture();
  fs::writeFileAtomic(f.pred / "A_1.ply", std::string("this is not a ply file\n"));
  std::string msg = ioErrorOf([&] { evaluateDataset(f.root, f.pred); });
  EXPECT_NE(msg.find((f.pred / "A_1.ply").string()), std::string::npos) << msg;

  PointCloud bare;
  bare.positions = sceneAGt().positions;
  io::PlyWriteParams wp;
  wp.reference_layout = false;  // positions only: no class_idx / instance_idx
  io::writePly((f.pred / "A_1.ply").string(), bare, wp);
  msg = ioErrorOf([&] { evaluateDataset(f.root, f.pred); });
  EXPECT_NE(msg.find((f.pred / "A_1.ply").string()), std::string::npos) << msg;
}

TEST(Evaluate, TruthWithoutTheStepNamesTheFile) {
  const Fixture f = makeFixture();
  fs::writeFileAtomic(f.root / "A" / "truth.json", testing::truthJson("A", {{}, {6, 7}}));  // no k = 2
  const std::string msg = ioErrorOf([&] { evaluateDataset(f.root, f.pred); });
  EXPECT_NE(msg.find("truth.json"), std::string::npos) << msg;
  EXPECT_NE(msg.find("step 2"), std::string::npos) << msg;
  // Without truth, the moved-object metric is simply not reported.
  DatasetEvalParams p;
  p.use_truth = false;
  EXPECT_TRUE(std::isnan(evaluateDataset(f.root, f.pred, p).overall.instance_transfer.moved_mean));
}

TEST(Evaluate, LoadChangedSince0RejectsMalformedTruth) {
  const auto dir = fixtures::freshDir();
  fs::writeFileAtomic(dir / "t.json", std::string("{\"steps\": [{\"k\": 0}]}"));
  EXPECT_NE(ioErrorOf([&] { loadChangedSince0(dir / "t.json"); }).find("changed_since_0"), std::string::npos);
  fs::writeFileAtomic(dir / "t.json", std::string("{nope"));
  EXPECT_NE(ioErrorOf([&] { loadChangedSince0(dir / "t.json"); }).find("t.json"), std::string::npos);
  fs::writeFileAtomic(dir / "t.json", testing::truthJson("s", {{}, {3, 4}}));
  const auto m = loadChangedSince0(dir / "t.json");
  EXPECT_EQ(m.at(1), (std::vector<std::int32_t>{3, 4}));
}

}  // namespace
}  // namespace rescan::eval
