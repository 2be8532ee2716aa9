// The change report scored against the truth, and the failure scores (unlabelled and wrong-instance
// rates, moved-object IT by size, per step index), on tiny inputs with hand-computed values.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "engine/core/error.h"
#include "engine/core/fs.h"
#include "engine/eval/changes.h"
#include "engine/eval/evaluate.h"
#include "engine/eval/metrics.h"
#include "tests/eval/eval_fixtures.h"
#include "tests/support/fixtures.h"

namespace rescan::eval {
namespace {

constexpr std::int32_t N = kNoInstance;

TEST(Changes, UidMapsToTheMajorityGtInstance) {
  // uid 3: GT 5 x2, GT 6 x1 -> 5; uid 4: GT 6 and GT 7 once each -> 6 (tie: smaller); uid 8: only on
  // unannotated GT points -> no entry; predicted "no instance" points do not vote.
  const std::vector<std::int32_t> pred{3, 3, 3, 4, 4, 8, N};
  const std::vector<std::int32_t> gt{5, 5, 6, 7, 6, N, 5};
  const auto m = uidToGtInstance(pred, gt);
  EXPECT_EQ(m.size(), 2u);
  EXPECT_EQ(m.at(3), 5);
  EXPECT_EQ(m.at(4), 6);
  EXPECT_THROW(uidToGtInstance(pred, std::vector<std::int32_t>{1}), InvalidArgument);
}

TEST(Changes, KnownFalseMoveHalvesThePrecision) {
  // Truth: 5 moved, 9 disappeared, 12 appeared. Report: 5 moved (right), 7 moved (a false move: 7 stayed),
  // 9 disappeared (right), uid 20 appeared on GT 12's points (right), uid 21 appeared on nothing (false).
  TruthChanges truth{{5}, {9}, {12}};
  const std::vector<ReportedChange> report{{5, ReportedKind::kMoved},
                                           {7, ReportedKind::kMoved},
                                           {9, ReportedKind::kDisappeared},
                                           {20, ReportedKind::kAppeared},
                                           {21, ReportedKind::kAppeared}};
  const std::map<std::int32_t, std::int32_t> now{{5, 5}, {7, 7}, {20, 12}};
  const StepChangeCounts c = scoreChanges(report, now, nullptr, truth);
  EXPECT_EQ(c.moved.reported, 2u);
  EXPECT_EQ(c.moved.correct, 1u);
  EXPECT_EQ(c.moved.truth, 1u);
  EXPECT_EQ(c.disappeared.reported, 1u);
  EXPECT_EQ(c.disappeared.correct, 1u);
  EXPECT_EQ(c.appeared.reported, 2u);
  EXPECT_EQ(c.appeared.correct, 1u);

  // Pooled: precision 3 / 5, recall 3 / 3; moved precision 1 / 2.
  StepCounts s;
  s.changes = c;
  const std::vector<StepCounts> steps{s};
  const ScopeResult r = computeScope(steps);
  EXPECT_EQ(r.change_report.scans, 1u);
  EXPECT_DOUBLE_EQ(r.change_report.moved.precision, 0.5);
  EXPECT_DOUBLE_EQ(r.change_report.moved.recall, 1.0);
  EXPECT_DOUBLE_EQ(r.change_report.all.precision, 0.6);
  EXPECT_DOUBLE_EQ(r.change_report.all.recall, 1.0);
}

TEST(Changes, DisappearedUidsAreMatchedInThePreviousScanAndCreditedOnce) {
  // uid 30 (a new object of an earlier step) covered GT 4 in scan k-1; reported disappeared twice
  // (the second is false), and uid 31 is not in scan k-1 at all (false).
  TruthChanges truth{{}, {4}, {}};
  const std::vector<ReportedChange> report{{30, ReportedKind::kDisappeared}, {30, ReportedKind::kDisappeared}, {31, ReportedKind::kDisappeared}};
  const std::map<std::int32_t, std::int32_t> before{{30, 4}}, now{};
  const StepChangeCounts c = scoreChanges(report, now, &before, truth);
  EXPECT_EQ(c.disappeared.reported, 3u);
  EXPECT_EQ(c.disappeared.correct, 1u);
  EXPECT_EQ(c.disappeared.truth, 1u);
  // nothing moved and nothing reported as moved: both undefined
  StepCounts s;
  s.changes = c;
  const std::vector<StepCounts> steps{s};
  const ScopeResult r = computeScope(steps);
  EXPECT_TRUE(std::isnan(r.change_report.moved.precision));
  EXPECT_TRUE(std::isnan(r.change_report.moved.recall));
  EXPECT_NEAR(r.change_report.disappeared.precision, 1.0 / 3.0, 1e-12);
}

TEST(Changes, DisappearedObjectsOfADatasetAreScoredAgainstTheRemovalsOfTheirStep) {
  // Step 0: chair 1, cup 2, box 3 and a wall (instance 0). Step 1: the cup is removed, chair 4 is new.
  // Step 2: chair 4 is removed. The engine's step 1 record: 2 disappeared (right: a step-1 uid is the
  // GT instance of scan 0), 3 disappeared (false: the box stayed), chair 4 appeared as uid 10 (right).
  // Its step 2 record: 10 disappeared (right: uid 10 covered GT 4 in scan 1), 3 disappeared (false).
  using testing::Part;
  const auto dir = fixtures::freshDir();
  const PointCloud g0 = testing::lineCloud({{200, 1, 0}, {100, 5, 1}, {50, 40, 2}, {80, 29, 3}});
  const PointCloud g1 = testing::lineCloud({{200, 1, 0}, {100, 5, 1}, {80, 29, 3}, {90, 5, 4}});
  const PointCloud g2 = testing::lineCloud({{200, 1, 0}, {100, 5, 1}, {80, 29, 3}});
  const std::string truth = R"({"steps": [
    {"k": 0, "objects": [{"instance": 0, "class": 1}, {"instance": 1, "class": 5}, {"instance": 2, "class": 40}, {"instance": 3, "class": 29}],
     "changes": [], "changed_since_0": []},
    {"k": 1, "objects": [{"instance": 0, "class": 1}, {"instance": 1, "class": 5}, {"instance": 3, "class": 29}, {"instance": 4, "class": 5}],
     "changes": [{"instance": 2, "type": "removed"}, {"instance": 4, "type": "new"}], "changed_since_0": [2, 4]},
    {"k": 2, "objects": [{"instance": 0, "class": 1}, {"instance": 1, "class": 5}, {"instance": 3, "class": 29}],
     "changes": [{"instance": 4, "type": "removed"}], "changed_since_0": [2, 4]}]})";
  testing::writeDataset(dir / "data", {{"D", {g0, g1, g2}, {}, truth}});
  // predictions: right labels, the new chair as uid 10
  PointCloud p1 = g1, p2 = g2;
  for (auto& i : p1.instance_id)
    if (i == 4) i = 10;
  std::filesystem::create_directories(dir / "pred");
  io::writePly((dir / "pred" / "D_1.ply").string(), p1);
  io::writePly((dir / "pred" / "D_2.ply").string(), p2);
  fs::writeFileAtomic(dir / "pred" / "steps" / "D_1.json",
                      R"({"changes": [{"uid": 2, "change": "disappeared"}, {"uid": 3, "change": "disappeared"}, {"uid": 10, "change": "appeared"}]})");
  fs::writeFileAtomic(dir / "pred" / "steps" / "D_2.json",
                      R"({"changes": [{"uid": 10, "change": "disappeared"}, {"uid": 3, "change": "disappeared"}]})");
  const EvalReport r = evaluateDataset(dir / "data", dir / "pred");
  const ChangeReportResult& c = r.overall.change_report;
  EXPECT_EQ(c.scans, 2u);
  EXPECT_DOUBLE_EQ(c.disappeared.precision, 0.5);  // 2 of 4 reported
  EXPECT_DOUBLE_EQ(c.disappeared.recall, 1.0);     // 2 of 2 removals
  EXPECT_DOUBLE_EQ(c.appeared.precision, 1.0);
  EXPECT_DOUBLE_EQ(c.appeared.recall, 1.0);
  ASSERT_EQ(r.by_step.size(), 2u);
  EXPECT_DOUBLE_EQ(r.by_step[1].change_report.disappeared.precision, 0.5);
  EXPECT_DOUBLE_EQ(r.by_step[1].change_report.disappeared.recall, 1.0);
}

TEST(Changes, TruthThresholdsAndUnannotatedObjects) {
  // Step 1: 2 moved 0.5 m (counts), 3 carried 1 cm and 2 degrees (below both thresholds), 4 turned 10
  // degrees in place (counts), 6 removed, 8 new, 9 unannotated clutter carried 0.5 m (class 0: left out).
  const auto dir = fixtures::freshDir();
  const std::string truth = R"({"steps": [
    {"k": 0, "objects": [{"instance": 2, "class": 5}, {"instance": 3, "class": 40}, {"instance": 4, "class": 5},
                         {"instance": 6, "class": 29}, {"instance": 9, "class": 0}], "changes": []},
    {"k": 1, "objects": [{"instance": 2, "class": 5}, {"instance": 3, "class": 40}, {"instance": 4, "class": 5},
                         {"instance": 8, "class": 39}, {"instance": 9, "class": 0}],
     "changes": [{"instance": 2, "type": "moved", "distance": 0.5, "yaw_deg": 0},
                 {"instance": 3, "type": "carried", "on": 2, "distance": 0.01, "yaw_deg": 2},
                 {"instance": 4, "type": "moved", "distance": 0.0, "yaw_deg": 10},
                 {"instance": 6, "type": "removed"}, {"instance": 8, "type": "new"},
                 {"instance": 9, "type": "carried", "on": 2, "distance": 0.5, "yaw_deg": 0}]}]})";
  fs::writeFileAtomic(dir / "truth.json", truth);
  const auto t = loadTruthChanges(dir / "truth.json");
  ASSERT_EQ(t.size(), 1u);
  EXPECT_EQ(t.at(1).moved, (std::vector<std::int32_t>{2, 4}));
  EXPECT_EQ(t.at(1).disappeared, (std::vector<std::int32_t>{6}));
  EXPECT_EQ(t.at(1).appeared, (std::vector<std::int32_t>{8}));

  fs::writeFileAtomic(dir / "bad.json", R"({"steps": [{"k": 0, "objects": []}, {"k": 1, "objects": [], "changes": [{"instance": 5, "type": "moved"}]}]})");
  EXPECT_THROW(loadTruthChanges(dir / "bad.json"), IoError);
}

TEST(Changes, StepRecordChanges) {
  const auto dir = fixtures::freshDir();
  fs::writeFileAtomic(dir / "s" / "steps" / "s_1.json",
                      R"({"changes": [{"uid": 1, "change": "moved"}, {"uid": 2, "change": "unchanged"}, {"uid": 3, "change": "appeared"}]})");
  const auto path = stepRecordPath(dir, "s", 1);
  ASSERT_TRUE(path.has_value());
  EXPECT_FALSE(stepRecordPath(dir, "s", 2).has_value());
  const auto c = loadReportedChanges(*path);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c[0].uid, 1);
  EXPECT_EQ(c[1].kind, ReportedKind::kAppeared);
  fs::writeFileAtomic(dir / "bad.json", R"({"changes": [{"uid": 1, "change": "teleported"}]})");
  EXPECT_THROW(loadReportedChanges(dir / "bad.json"), IoError);
}

TEST(Changes, StepRecordPlacesAreOptional) {
  // A record written before from / to existed reads as before; a new one gives both places.
  const auto dir = fixtures::freshDir();
  fs::writeFileAtomic(dir / "old.json", R"({"changes": [{"uid": 1, "class": 5, "change": "moved", "distance": 0.5, "yaw_deg": 10}]})");
  const auto old_changes = loadReportedChanges(dir / "old.json");
  ASSERT_EQ(old_changes.size(), 1u);
  EXPECT_EQ(old_changes[0].class_id, 5);
  EXPECT_DOUBLE_EQ(old_changes[0].distance, 0.5);
  EXPECT_FALSE(old_changes[0].from.has_value());
  EXPECT_FALSE(old_changes[0].to.has_value());
  fs::writeFileAtomic(dir / "new.json", R"({"changes": [{"uid": 1, "change": "moved", "from": {"x": 1, "z": 2, "yaw_deg": 0},
                                            "to": {"x": 1.5, "z": 2, "yaw_deg": 10}},
                                            {"uid": 2, "change": "unchanged", "from": {"x": 0, "z": 0, "yaw_deg": 0}}]})");
  const auto both = loadReportedChanges(dir / "new.json", /*keep_unchanged=*/true);
  ASSERT_EQ(both.size(), 2u);
  ASSERT_TRUE(both[0].from && both[0].to);
  EXPECT_EQ(*both[0].to, (FloorPlace{1.5, 2, 10}));
  EXPECT_EQ(both[1].kind, ReportedKind::kUnchanged);
  fs::writeFileAtomic(dir / "bad.json", R"({"changes": [{"uid": 1, "change": "moved", "to": {"x": 1}}]})");
  EXPECT_THROW(loadReportedChanges(dir / "bad.json"), IoError);
}

// A truth.json pose: yaw (degrees) about +Y, then (x, 0, z); 16 numbers row-major.
std::string poseJson(double x, double z, double yaw_deg) {
  const double a = yaw_deg * 3.14159265358979323846 / 180.0, c = std::cos(a), s = std::sin(a);
  char b[256];
  std::snprintf(b, sizeof b, "[%.17g, 0, %.17g, %.17g, 0, 1, 0, 0, %.17g, 0, %.17g, %.17g, 0, 0, 0, 1]", c, s, x, -s, c, z);
  return b;
}

TEST(Changes, CheckSetsTheTruthBesideEachReportAndFlagsTheDisagreements) {
  // Truth of step 1: 2 moved from (1, 1) to (2, 1) turning 90 degrees, 3 moved 1 m, 4 removed, 8 new, 5 moved
  // 1 cm (unchanged within the tolerance). The engine: uid 2 moved (ok), 3 unchanged (missed), 5 moved
  // (false), 4 moved (wrong kind: it was removed); nothing on 8's points (missed, not found).
  const auto dir = fixtures::freshDir();
  const std::string truth = R"({"steps": [
    {"k": 0, "objects": [{"instance": 2, "class": 5, "pose": )" + poseJson(1, 1, 0) + R"(}, {"instance": 3, "class": 5, "pose": )" +
                            poseJson(0, 0, 0) + R"(}, {"instance": 4, "class": 7, "pose": )" + poseJson(3, 3, 0) +
                            R"(}, {"instance": 5, "class": 7, "pose": )" + poseJson(4, 4, 0) + R"(}], "changes": []},
    {"k": 1, "objects": [{"instance": 2, "class": 5, "pose": )" + poseJson(2, 1, 90) + R"(}, {"instance": 3, "class": 5, "pose": )" +
                            poseJson(1, 0, 0) + R"(}, {"instance": 5, "class": 7, "pose": )" + poseJson(4.01, 4, 0) +
                            R"(}, {"instance": 8, "class": 39, "pose": )" + poseJson(5, 5, 0) + R"(}],
     "changes": [{"instance": 2, "type": "moved", "distance": 1.0, "yaw_deg": 90},
                 {"instance": 3, "type": "moved", "distance": 1.0, "yaw_deg": 0},
                 {"instance": 4, "type": "removed"}, {"instance": 8, "type": "new"},
                 {"instance": 5, "type": "moved", "distance": 0.01, "yaw_deg": 0}]}]})";
  fs::writeFileAtomic(dir / "truth.json", truth);
  const TruthChanges t = loadTruthChanges(dir / "truth.json").at(1);
  ASSERT_EQ(t.details.size(), 5u);  // by instance: 2, 3, 4, 5, 8
  EXPECT_EQ(t.details[0].kind, ReportedKind::kMoved);
  ASSERT_TRUE(t.details[0].from && t.details[0].to);
  EXPECT_NEAR(t.details[0].from->x, 1.0, 1e-9);
  EXPECT_NEAR(t.details[0].to->x, 2.0, 1e-9);
  EXPECT_NEAR(t.details[0].yaw_deg, 90.0, 1e-6);
  EXPECT_EQ(t.details[2].kind, ReportedKind::kDisappeared);
  EXPECT_FALSE(t.details[2].to.has_value());
  EXPECT_EQ(t.details[3].kind, ReportedKind::kUnchanged);  // 1 cm
  EXPECT_EQ(t.details[4].kind, ReportedKind::kAppeared);
  EXPECT_FALSE(t.details[4].from.has_value());

  const std::vector<ReportedChange> report{
      {.uid = 2, .kind = ReportedKind::kMoved, .class_id = 5, .distance = 0.98, .yaw_deg = 88, .from = FloorPlace{1, 1, 0}, .to = FloorPlace{1.98, 1, 88}},
      {.uid = 3, .kind = ReportedKind::kUnchanged, .class_id = 5},
      {.uid = 4, .kind = ReportedKind::kMoved, .class_id = 7},
      {.uid = 5, .kind = ReportedKind::kMoved, .class_id = 7},
      {.uid = 6, .kind = ReportedKind::kUnchanged, .class_id = 7}};
  const std::map<std::int32_t, std::int32_t> now{{2, 2}, {3, 3}, {4, 4}, {5, 5}, {6, 6}};
  const std::vector<ChangeCheck> checks = checkChanges(report, now, nullptr, t);
  ASSERT_EQ(checks.size(), 5u);
  using V = ChangeCheck::Verdict;
  EXPECT_EQ(checks[0].verdict, V::kOk);
  ASSERT_TRUE(checks[0].truth && checks[0].engine);
  EXPECT_NEAR(checks[0].truth->to->x, checks[0].engine->to->x, 0.05);
  EXPECT_EQ(checks[1].verdict, V::kMissed);
  EXPECT_EQ(checks[1].uid, 3);
  EXPECT_EQ(checks[2].verdict, V::kWrongKind);
  EXPECT_EQ(checks[2].truth->kind, ReportedKind::kDisappeared);
  EXPECT_EQ(checks[3].verdict, V::kFalse);
  EXPECT_EQ(checks[4].verdict, V::kMissed);
  EXPECT_EQ(checks[4].instance, 8);
  EXPECT_FALSE(checks[4].engine.has_value());
  EXPECT_EQ(verdictName(V::kWrongKind), "wrong kind");
  // The same tolerance as the engine's: the 1 cm move is unchanged, a 4 cm one would be moved.
  EXPECT_FALSE(TruthChangeParams{}.moved.moved(0.01, 0.0));
  EXPECT_TRUE(TruthChangeParams{}.moved.moved(0.04, 0.0));
}

// n points of GT instance g predicted as p (class 5 throughout).
void add(std::vector<std::int32_t>& gi, std::vector<std::int32_t>& pi, std::size_t n, std::int32_t g, std::int32_t p) {
  gi.insert(gi.end(), n, g);
  pi.insert(pi.end(), n, p);
}

TEST(FailureScores, KnownUnlabelledAndWrongPoints) {
  // GT instance 0: 10 points, 6 right, 3 predicted without an instance, 1 given instance 1.
  // GT instance 1: 10 points, all right. 5 unannotated GT points (N) predicted as 1: not counted.
  // Labelled GT points 20: unlabelled 3 / 20 = 0.15, wrong 1 / 20 = 0.05.
  std::vector<std::int32_t> gi, pi;
  add(gi, pi, 6, 0, 0);
  add(gi, pi, 3, 0, N);
  add(gi, pi, 1, 0, 1);
  add(gi, pi, 10, 1, 1);
  add(gi, pi, 5, N, 1);
  const std::vector<std::int32_t> cls(gi.size(), 5);
  const StepCounts s = countStep({cls, gi, cls, pi, nullptr, std::vector<std::int32_t>{0}}, "s", 1);
  EXPECT_EQ(s.instances.at(0).unlabelled, 3u);
  const std::vector<StepCounts> steps{s};
  const ScopeResult r = computeScope(steps);
  EXPECT_EQ(r.instance_transfer.labelled_points, 20u);
  EXPECT_DOUBLE_EQ(r.instance_transfer.unlabelled_rate, 0.15);
  EXPECT_DOUBLE_EQ(r.instance_transfer.wrong_instance_rate, 0.05);
  // the changed instance 0 (10 points) is in the smallest size class: IoU tp / (tp + fp + fn) = 6 / (6 + 0 + 4)
  ASSERT_EQ(r.instance_transfer.moved_by_size.size(), 3u);
  EXPECT_EQ(r.instance_transfer.moved_by_size[0].moved_instances, 1u);
  EXPECT_NEAR(r.instance_transfer.moved_by_size[0].moved_mean, 6.0 / 10.0, 1e-12);
  EXPECT_TRUE(std::isnan(r.instance_transfer.moved_by_size[1].moved_mean));
}

TEST(FailureScores, SizeBinsAndStepIndexPooling) {
  // Scene a step 1: changed instance 0 with 300 points, all right (bin 300-3000, IoU 1).
  // Scene b step 1: changed instance 0 with 3001 points, none predicted (bin > 3000, IoU 0).
  // Scene a step 2: changed instance 0 with 299 points, all right (bin < 300, IoU 1).
  auto step = [](std::size_t n, bool right, const std::string& scene, int k) {
    std::vector<std::int32_t> gi(n, 0), pi(n, right ? 0 : N), cls(n, 5);
    return countStep({cls, gi, cls, pi, nullptr, std::vector<std::int32_t>{0}}, scene, k);
  };
  const std::vector<StepCounts> steps{step(300, true, "a", 1), step(3001, false, "b", 1), step(299, true, "a", 2)};
  const EvalReport r = computeReport(steps);
  const auto& bins = r.overall.instance_transfer.moved_by_size;
  EXPECT_EQ(bins[0].moved_instances, 1u);
  EXPECT_EQ(bins[1].moved_instances, 1u);
  EXPECT_EQ(bins[2].moved_instances, 1u);
  EXPECT_DOUBLE_EQ(bins[0].moved_mean, 1.0);
  EXPECT_DOUBLE_EQ(bins[1].moved_mean, 1.0);
  EXPECT_DOUBLE_EQ(bins[2].moved_mean, 0.0);
  ASSERT_EQ(r.by_step.size(), 2u);
  EXPECT_EQ(r.by_step[0].k, 1);
  EXPECT_EQ(r.by_step[0].scans, 2u);
  EXPECT_DOUBLE_EQ(r.by_step[0].instance_transfer.moved_mean, 0.5);
  EXPECT_DOUBLE_EQ(r.by_step[0].instance_transfer.unlabelled_rate, 3001.0 / 3301.0);
  EXPECT_EQ(r.by_step[1].k, 2);
  EXPECT_DOUBLE_EQ(r.by_step[1].instance_transfer.moved_mean, 1.0);
  const std::string json = toJson(r);
  EXPECT_NE(json.find("\"by_step\""), std::string::npos);
  EXPECT_NE(json.find("\"unlabelled_rate\""), std::string::npos);
}

}  // namespace
}  // namespace rescan::eval
