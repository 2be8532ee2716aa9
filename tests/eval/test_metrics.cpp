// Hand-computed cases for the evaluation metrics (engine/eval/metrics.h). Every expected value is
// worked out in the comment above its check. Conventions: "(c, i)" is a point's class c and instance i,
// N = no instance; instance *values* of the Instance Transfer confusion are i + 1 (0 = none).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "engine/core/error.h"
#include "engine/eval/metrics.h"

namespace rescan::eval {
namespace {

constexpr std::int32_t N = kNoInstance;

struct ScanBuilder {
  std::vector<std::int32_t> gc, gi, pc, pi;
  // n points with GT (g_class, g_inst) predicted as (p_class, p_inst).
  ScanBuilder& add(std::size_t n, std::int32_t g_class, std::int32_t g_inst, std::int32_t p_class,
                   std::int32_t p_inst) {
    gc.insert(gc.end(), n, g_class);
    gi.insert(gi.end(), n, g_inst);
    pc.insert(pc.end(), n, p_class);
    pi.insert(pi.end(), n, p_inst);
    return *this;
  }
  StepLabels labels(const store::Equivalences* eq = nullptr,
                    std::optional<std::vector<std::int32_t>> changed = std::nullopt) const {
    return {gc, gi, pc, pi, eq, std::move(changed)};
  }
  StepCounts count(const std::string& scene = "s", int k = 1, const store::Equivalences* eq = nullptr,
                   std::optional<std::vector<std::int32_t>> changed = std::nullopt) const {
    return countStep(labels(eq, std::move(changed)), scene, k);
  }
};

ScopeResult scopeOf(std::initializer_list<StepCounts> steps) {
  std::vector<StepCounts> v(steps);
  return computeScope(v);
}
ScopeResult scopeOf(const ScanBuilder& b) { return scopeOf({b.count()}); }

const VariantResult& nyu(const ScopeResult& s) { return s.variants.at(0); }
const VariantResult& scannet(const ScopeResult& s) { return s.variants.at(1); }
const ClassIoU& iouOf(const VariantResult& v, std::int32_t c) {
  for (const auto& x : v.semantic_label.classes)
    if (x.class_id == c) return x;
  throw std::runtime_error("class not in table");
}
const ClassAp& apOf(const VariantResult& v, std::int32_t c) {
  for (const auto& x : v.semantic_instance.classes)
    if (x.class_id == c) return x;
  throw std::runtime_error("class not in table");
}
const InstanceIoU& instOf(const StepCounts& s, std::int32_t id) {
  for (const auto& x : s.instances)
    if (x.instance == id) return x;
  throw std::runtime_error("instance not in scan");
}

constexpr double kEps = 1e-12;

TEST(Metrics, ApOverlapsAreScanNets) {
  // np.arange(0.5, 0.95, 0.05) has nine entries, 0.50 .. 0.90 (0.95 excluded).
  const auto o = scannetApOverlaps();
  ASSERT_EQ(o.size(), 9u);
  EXPECT_EQ(o[0], 0.5);
  EXPECT_NEAR(o[8], 0.9, 1e-12);
  // numpy's fill: 0.5 + i * ((0.5 + 0.05) - 0.5), so the fifth entry is slightly above 0.7.
  EXPECT_EQ(o[4], 0.5 + 4 * ((0.5 + 0.05) - 0.5));
  EXPECT_GT(o[4], 0.7);
}

TEST(Metrics, ScanNetVariantClasses) {
  const auto v = scannetVariant();
  EXPECT_EQ(v.semantic,
            (std::vector<std::int32_t>{1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 14, 16, 24, 28, 33, 34, 36, 39}));
  EXPECT_EQ(v.instance, (std::vector<std::int32_t>{3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 14, 16, 24, 28, 33, 34, 36, 39}));
  EXPECT_EQ(nyu40Variant().semantic.size(), 40u);
  EXPECT_EQ(variantsByName("all").size(), 2u);
  EXPECT_THROW(variantsByName("coco"), InvalidArgument);
}

TEST(Metrics, AveragePrecisionWithEqualScoresIsRecallTimesOnePlusPrecisionOverTwo) {
  // 3 TP, 1 FP, 2 unmatched GT: p = 3/4, r = 3/5, AP = r (1 + p) / 2 = 0.6 * 1.75 / 2 = 0.525.
  std::vector<Detection> d = {{1.0, true}, {1.0, false}, {1.0, true}, {1.0, true}};
  EXPECT_NEAR(averagePrecision(d, 2), 0.525, kEps);
  // 1 TP only: p = r = 1 -> 1.
  EXPECT_NEAR(averagePrecision(std::vector<Detection>{{1.0, true}}, 0), 1.0, kEps);
  // No detection at all -> 0.
  EXPECT_EQ(averagePrecision({}, 3), 0.0);
}

TEST(Metrics, AveragePrecisionGeneralCurve) {
  // Scores 0.9 TP, 0.8 FP, 0.7 TP, one hard FN. Ascending: 0.7 T, 0.8 F, 0.9 T; cumsum 1, 1, 2.
  //   threshold 0.7: tp 2, fp 1, fn 1 -> p 2/3, r 2/3
  //   threshold 0.8: tp 1, fp 1, fn 2 -> p 1/2, r 1/3
  //   threshold 0.9: tp 1, fp 0, fn 2 -> p 1,   r 1/3
  //   artificial:                        p 1,   r 0
  // Widths from [r0, r0, r1, r2, r3, 0] * [-0.5, 0, 0.5]: 1/6, 1/6, 1/6, 1/6.
  // AP = (2/3 + 1/2 + 1 + 1) / 6 = 19/36.
  std::vector<Detection> d = {{0.9, true}, {0.8, false}, {0.7, true}};
  EXPECT_NEAR(averagePrecision(d, 1), 19.0 / 36.0, kEps);
}

TEST(Metrics, PerfectPrediction) {
  // wall (1,0) 300, floor (2,1) 300, chairs (5,6) 150 and (5,7) 150, table (7,5) 200, unlabelled 50.
  ScanBuilder b;
  b.add(300, 1, 0, 1, 0).add(300, 2, 1, 2, 1).add(150, 5, 6, 5, 6).add(150, 5, 7, 5, 7).add(200, 7, 5, 7, 5);
  b.add(50, 0, N, 0, N);
  const auto s = scopeOf(b);
  // Every class present has IoU 1; four classes defined (1, 2, 5, 7).
  EXPECT_NEAR(nyu(s).semantic_label.mean_iou, 1.0, kEps);
  EXPECT_EQ(nyu(s).semantic_label.classes_counted, 4u);
  EXPECT_TRUE(std::isnan(iouOf(nyu(s), 3).iou));
  // Every GT instance matched (IoU 1), no FP: p = r = 1 at every threshold.
  EXPECT_NEAR(nyu(s).semantic_instance.ap, 1.0, kEps);
  EXPECT_NEAR(nyu(s).semantic_instance.ap50, 1.0, kEps);
  EXPECT_NEAR(nyu(s).semantic_instance.ap25, 1.0, kEps);
  EXPECT_EQ(nyu(s).semantic_instance.classes_counted, 4u);
  EXPECT_EQ(apOf(nyu(s), 5).gt_instances, 2u);
  // ScanNet variant: semantic classes 1, 2, 5, 7 are in its 20; instance classes 5 and 7 in its 18.
  EXPECT_NEAR(scannet(s).semantic_label.mean_iou, 1.0, kEps);
  EXPECT_NEAR(scannet(s).semantic_instance.ap50, 1.0, kEps);
  EXPECT_EQ(scannet(s).semantic_instance.classes_counted, 2u);
  // Instance Transfer: 5 GT instances, each IoU 1.
  EXPECT_NEAR(s.instance_transfer.mean, 1.0, kEps);
  EXPECT_EQ(s.instance_transfer.instances, 5u);
  EXPECT_TRUE(std::isnan(s.instance_transfer.moved_mean));
}

ScanBuilder swappedChairs() {
  // floor (2,1) 400 correct; chair A (5,6) 200 predicted as id 7; chair B (5,7) 200 predicted as id 6.
  ScanBuilder b;
  b.add(400, 2, 1, 2, 1).add(200, 5, 6, 5, 7).add(200, 5, 7, 5, 6);
  return b;
}

TEST(Metrics, SwappedChairsWithoutEquivalence) {
  const auto b = swappedChairs();
  const auto c = b.count();
  const auto s = scopeOf({c});
  // Classes are all right: Semantic Label 1. Masks 7 and 6 each cover one chair exactly: AP 1.
  EXPECT_NEAR(nyu(s).semantic_label.mean_iou, 1.0, kEps);
  EXPECT_NEAR(nyu(s).semantic_instance.ap, 1.0, kEps);
  // Instance Transfer: row of A (value 7) = {8: 200}, TP 0 -> IoU 0; B likewise 0; floor 1.
  // Mean = (1 + 0 + 0) / 3 = 1/3.
  EXPECT_NEAR(instOf(c, 6).iou, 0.0, kEps);
  EXPECT_NEAR(instOf(c, 7).iou, 0.0, kEps);
  EXPECT_NEAR(s.instance_transfer.mean, 1.0 / 3.0, kEps);
}

TEST(Metrics, SwappedChairsWithEquivalences) {
  const auto b = swappedChairs();
  // Lines "6 | 7" and "7 | 6": row 7 takes column 8 (200 > 0) and row 8 column 7: both TP 200.
  // Column sums after the swap: 200 each. IoU 1, 1, floor 1 -> mean 1.
  store::Equivalences both;
  both.groups = {{6, {7}}, {7, {6}}};
  const auto c = b.count("s", 1, &both);
  EXPECT_NEAR(instOf(c, 6).iou, 1.0, kEps);
  EXPECT_EQ(instOf(c, 6).credited, 7);
  EXPECT_EQ(instOf(c, 7).credited, 6);
  EXPECT_NEAR(scopeOf({c}).instance_transfer.mean, 1.0, kEps);

  // Only "6 | 7": row 7 becomes {7: 200, 8: 0}; row 8 stays {7: 200}. Column 7 sums to 400.
  // IoU_A = 200 / (200 + (400 - 200) + 0) = 0.5; IoU_B = 0 / (0 + 0 + 200) = 0. Mean (1 + 0.5 + 0) / 3 = 0.5.
  store::Equivalences one;
  one.groups = {{6, {7}}};
  const auto c1 = b.count("s", 1, &one);
  EXPECT_NEAR(instOf(c1, 6).iou, 0.5, kEps);
  EXPECT_EQ(instOf(c1, 6).fp, 200u);
  EXPECT_NEAR(instOf(c1, 7).iou, 0.0, kEps);
  EXPECT_NEAR(scopeOf({c1}).instance_transfer.mean, 0.5, kEps);
}

TEST(Metrics, EquivalenceNeverSwapsACorrectIdAway) {
  // Correct prediction with "6 | 7": the base's own column (200) beats column 8 (0), so no swap.
  // (The reference script always swapped to the best *other* id, which would score 0 here.)
  ScanBuilder b;
  b.add(200, 5, 6, 5, 6).add(200, 5, 7, 5, 7);
  store::Equivalences eq;
  eq.groups = {{6, {7}}, {7, {6}}};
  const auto c = b.count("s", 1, &eq);
  EXPECT_NEAR(instOf(c, 6).iou, 1.0, kEps);
  EXPECT_EQ(instOf(c, 6).credited, 6);
  // Partial: A's points 120 as 6, 80 as 7 -> keeps 6 (120 > 80): TP 120.
  ScanBuilder p;
  p.add(120, 5, 6, 5, 6).add(80, 5, 6, 5, 7).add(200, 5, 7, 5, 7);
  const auto cp = p.count("s", 1, &eq);
  EXPECT_EQ(instOf(cp, 6).tp, 120u);
  EXPECT_EQ(instOf(cp, 6).credited, 6);
}

TEST(Metrics, PredictionOnUnlabelledAndIgnoredPoints) {
  // GT: chair (5,6) 200, floor (2,1) 400, unlabelled (0,N) 300.
  // Pred: chair correct; floor 300 correct + 100 as (5,9); unlabelled 200 as (5,8) + 100 as (5,9).
  // Mask 8 = 200 points all on unlabelled GT; mask 9 = 100 on floor + 100 on unlabelled.
  ScanBuilder b;
  b.add(200, 5, 6, 5, 6).add(300, 2, 1, 2, 1).add(100, 2, 1, 5, 9).add(200, 0, N, 5, 8).add(100, 0, N, 5, 9);
  const auto c = b.count();
  const auto s = scopeOf({c});
  // Semantic (GT 0 rows ignored): chair TP 200, FP 100 (floor rows) -> 2/3; floor TP 300, FN 100 -> 3/4.
  // Mean (2/3 + 3/4) / 2 = 17/24, in both variants (1, 2, 5 are ScanNet classes).
  EXPECT_NEAR(iouOf(nyu(s), 5).iou, 2.0 / 3.0, kEps);
  EXPECT_NEAR(nyu(s).semantic_label.mean_iou, 17.0 / 24.0, kEps);
  EXPECT_NEAR(scannet(s).semantic_label.mean_iou, 17.0 / 24.0, kEps);
  // NYU40 AP, chair: GT 6 matched by mask 6 (TP). Mask 8: 200/200 on void (class 0) > any threshold ->
  // not a FP. Mask 9: void 100 of 200 = 0.5 (floor is a valid class); 0.5 <= th for th >= 0.5 -> FP,
  // but 0.5 > 0.25 -> ignored at 0.25. So chair AP = r(1+p)/2 = 1 * 1.5 / 2 = 0.75 at 0.50..0.90, 1 at 0.25.
  const auto& chair = apOf(nyu(s), 5);
  EXPECT_NEAR(chair.ap, 0.75, kEps);
  EXPECT_NEAR(chair.ap50, 0.75, kEps);
  EXPECT_NEAR(chair.ap25, 1.0, kEps);
  // Floor: mask 1 (300 points) vs GT 1 (400): IoU 0.75, matches for th 0.50 .. 0.70 (five thresholds;
  // the sixth, 0.75 in numpy's arithmetic, is not exceeded); beyond, a hard FN plus an FP -> AP 0.
  // Floor AP = 5/9, AP50 1, AP25 1.
  const auto& floor = apOf(nyu(s), 2);
  EXPECT_NEAR(floor.ap, 5.0 / 9.0, kEps);
  EXPECT_NEAR(floor.ap50, 1.0, kEps);
  // Means over the two classes with GT: AP (0.75 + 5/9) / 2 = 47/72, AP50 0.875, AP25 1.
  EXPECT_NEAR(nyu(s).semantic_instance.ap, 47.0 / 72.0, kEps);
  EXPECT_NEAR(nyu(s).semantic_instance.ap50, 0.875, kEps);
  EXPECT_NEAR(nyu(s).semantic_instance.ap25, 1.0, kEps);
  // ScanNet AP: floor is not an instance class, so mask 9 is 200/200 on void: ignored. Chair AP 1.
  EXPECT_NEAR(scannet(s).semantic_instance.ap, 1.0, kEps);
  EXPECT_EQ(scannet(s).semantic_instance.classes_counted, 1u);
  // Instance Transfer: floor row {2: 300, 10: 100} -> 300 / 400 = 0.75; chair 200 / 200 = 1. Mean 0.875.
  // (Predictions on GT points without instance add to columns 9 and 10, which no GT instance owns.)
  EXPECT_NEAR(instOf(c, 1).iou, 0.75, kEps);
  EXPECT_NEAR(s.instance_transfer.mean, 0.875, kEps);
}

TEST(Metrics, InstancesUnder100PointsAreDropped) {
  // GT: chair (5,6) 99, table (7,5) 150, lamp (35,3) 80, lamp (35,4) 200, unlabelled 40.
  // Pred: chair, table, big lamp correct; small lamp's 80 points and the 40 unlabelled as mask 3 (120).
  ScanBuilder b;
  b.add(99, 5, 6, 5, 6).add(150, 7, 5, 7, 5).add(80, 35, 3, 35, 3).add(200, 35, 4, 35, 4).add(40, 0, N, 35, 3);
  const auto c = b.count();
  const auto s = scopeOf({c});
  // Chair: its only GT (99) and its mask (99) are both dropped -> no GT -> AP undefined, not counted.
  EXPECT_TRUE(std::isnan(apOf(nyu(s), 5).ap));
  EXPECT_EQ(apOf(nyu(s), 5).gt_instances, 0u);
  EXPECT_EQ(apOf(nyu(s), 5).pred_instances, 0u);
  // Lamp: GT 4 matched (TP). Mask 3 (120) overlaps the small GT 3 by 80: IoU 80/120 = 0.667 -> "found"
  // (not FP) for th <= 0.65; above, ignored points = 40 void + 80 on the small GT = 120/120 -> not FP.
  // Lamp AP 1; table AP 1; two classes counted -> AP 1.
  EXPECT_NEAR(apOf(nyu(s), 35).ap, 1.0, kEps);
  EXPECT_EQ(apOf(nyu(s), 35).gt_instances, 1u);
  EXPECT_NEAR(nyu(s).semantic_instance.ap, 1.0, kEps);
  EXPECT_EQ(nyu(s).semantic_instance.classes_counted, 2u);
  // Instance Transfer has no size limit: lamp 3 TP 80, column 4 = 80 + 40 -> 2/3; others 1.
  // Mean over 4 instances = (2/3 + 3) / 4 = 11/12.
  EXPECT_NEAR(instOf(c, 3).iou, 2.0 / 3.0, kEps);
  EXPECT_NEAR(s.instance_transfer.mean, 11.0 / 12.0, kEps);
}

TEST(Metrics, MaskHalfOnSmallInstanceIsAFalsePositive) {
  // GT: chair (5,6) 150 correct; small chair (5,7) 60 predicted as (5,9); table (7,5) 260, of which 200
  // correct and 60 predicted as (5,9). Mask 9 = 120 points: 60 on the small chair, 60 on the table.
  // Chair class: GT 6 matched (TP); GT 7 dropped (< 100). Mask 9 vs small chair: IoU 60/120 = 0.5,
  // "found" only at th 0.25. At th >= 0.5 its ignored share is 60 (small GT) / 120 = 0.5 <= th -> FP.
  // Chair AP50 = r(1+p)/2 with p 1/2, r 1 = 0.75; AP25 = 1.
  ScanBuilder b;
  b.add(150, 5, 6, 5, 6).add(60, 5, 7, 5, 9).add(200, 7, 5, 7, 5).add(60, 7, 5, 5, 9);
  const auto s = scopeOf(b);
  EXPECT_NEAR(apOf(nyu(s), 5).ap50, 0.75, kEps);
  EXPECT_NEAR(apOf(nyu(s), 5).ap25, 1.0, kEps);
}

TEST(Metrics, ClassAbsentFromGt) {
  // GT: chair (5,6) 200, floor (2,1) 300. Pred: chair correct; floor 150 correct, 150 as sofa (6,9).
  ScanBuilder b;
  b.add(200, 5, 6, 5, 6).add(150, 2, 1, 2, 1).add(150, 2, 1, 6, 9);
  const auto s = scopeOf(b);
  // Semantic: chair 1; floor 150 / 300 = 0.5; sofa TP 0, FP 150 -> IoU 0 (defined, so it counts).
  // Mean (1 + 0.5 + 0) / 3 = 0.5; every other class undefined.
  EXPECT_NEAR(iouOf(nyu(s), 6).iou, 0.0, kEps);
  EXPECT_EQ(nyu(s).semantic_label.classes_counted, 3u);
  EXPECT_NEAR(nyu(s).semantic_label.mean_iou, 0.5, kEps);
  // AP: sofa has no GT -> undefined, not counted although predicted. Floor: mask 1 IoU 150/300 = 0.5,
  // not > 0.5 -> hard FN + FP at 0.5..0.9 (AP 0), TP at 0.25 (AP 1). Chair 1.
  // AP = (1 + 0) / 2 = 0.5, AP50 0.5, AP25 1.
  EXPECT_TRUE(std::isnan(apOf(nyu(s), 6).ap));
  EXPECT_EQ(apOf(nyu(s), 6).pred_instances, 1u);
  EXPECT_NEAR(nyu(s).semantic_instance.ap, 0.5, kEps);
  EXPECT_NEAR(nyu(s).semantic_instance.ap50, 0.5, kEps);
  EXPECT_NEAR(nyu(s).semantic_instance.ap25, 1.0, kEps);
}

TEST(Metrics, PredictionOutsideTheClassSetIsAMiss) {
  // Chair (5,6) 200: 100 predicted chair, 100 predicted class 41 (not NYU40). Class 41 is a miss for the
  // chair (FN 100) and a FP for nobody: IoU 100/200 = 0.5, the only defined class.
  ScanBuilder b;
  b.add(100, 5, 6, 5, 6).add(100, 5, 6, 41, 6);
  const auto s = scopeOf(b);
  EXPECT_NEAR(nyu(s).semantic_label.mean_iou, 0.5, kEps);
  EXPECT_EQ(nyu(s).semantic_label.classes_counted, 1u);
  // The mask of id 6 has 100 chair + 100 class-41 votes: tie -> smaller id, chair. IoU 1 -> AP 1.
  EXPECT_NEAR(nyu(s).semantic_instance.ap, 1.0, kEps);
}

TEST(Metrics, ScanNetVariantIgnoresOtherClasses) {
  // chair (5,6) 200 correct; blinds (13,2) 200 predicted as (5,2). Blinds is not a ScanNet class.
  ScanBuilder b;
  b.add(200, 5, 6, 5, 6).add(200, 13, 2, 5, 2);
  const auto s = scopeOf(b);
  // NYU40: chair TP 200, FP 200 -> 0.5; blinds 0 -> mean 0.25. ScanNet: blinds rows ignored -> chair 1.
  EXPECT_NEAR(nyu(s).semantic_label.mean_iou, 0.25, kEps);
  EXPECT_NEAR(scannet(s).semantic_label.mean_iou, 1.0, kEps);
  // NYU40 AP: chair TP + FP (mask 2 on valid blinds GT) -> 0.75; blinds has GT but no blinds mask -> 0.
  // Mean 0.375. ScanNet: mask 2 lies wholly on void (blinds) -> ignored -> chair AP 1.
  EXPECT_NEAR(nyu(s).semantic_instance.ap, 0.375, kEps);
  EXPECT_NEAR(scannet(s).semantic_instance.ap, 1.0, kEps);
}

TEST(Metrics, AllUnlabelledPrediction) {
  ScanBuilder b;
  b.add(300, 1, 0, 0, N).add(300, 2, 1, 0, N).add(150, 5, 6, 0, N).add(200, 7, 5, 0, N);
  const auto s = scopeOf(b);
  // Every GT class: TP 0, FN > 0 -> IoU 0; mean 0. No mask: classes with GT get AP 0. Every instance 0.
  EXPECT_NEAR(nyu(s).semantic_label.mean_iou, 0.0, kEps);
  EXPECT_EQ(nyu(s).semantic_label.classes_counted, 4u);
  EXPECT_NEAR(nyu(s).semantic_instance.ap50, 0.0, kEps);
  EXPECT_EQ(nyu(s).semantic_instance.classes_counted, 4u);
  EXPECT_NEAR(s.instance_transfer.mean, 0.0, kEps);
}

TEST(Metrics, SeveralScenesArePooledOrAveragedAsSpecified) {
  // Scene A step 1: chair (5,6) 100 and table (7,5) 100, both correct.
  // Scene B step 1: chair (5,6) 300 predicted as table (7,5).
  ScanBuilder a, b;
  a.add(100, 5, 6, 5, 6).add(100, 7, 5, 7, 5);
  b.add(300, 5, 6, 7, 5);
  std::vector<StepCounts> steps = {a.count("A", 1), b.count("B", 1)};
  const auto r = computeReport(steps);
  // Semantic Label pools one confusion matrix: chair TP 100, FN 300 -> 0.25; table TP 100, FP 300 ->
  // 0.25; mean 0.25 (a mean of per-scan means would be (1 + 0) / 2 = 0.5).
  EXPECT_NEAR(nyu(r.overall).semantic_label.mean_iou, 0.25, kEps);
  // Instance Transfer: scan A mean 1, scan B (row 7 = {6: 300}, TP 0) mean 0 -> mean over scans 0.5
  // (an instance mean would give 2/3, a point-pooled IoU 0.4).
  EXPECT_NEAR(r.overall.instance_transfer.mean, 0.5, kEps);
  EXPECT_EQ(r.overall.instance_transfer.scans, 2u);
  // AP pools detections: chair TP (A) + hard FN (B) -> p 1, r 0.5 -> 0.5; table TP (A) + FP (B's mask 5,
  // no table GT in B) -> p 0.5, r 1 -> 0.75. AP50 = (0.5 + 0.75) / 2 = 0.625.
  EXPECT_NEAR(nyu(r.overall).semantic_instance.ap50, 0.625, kEps);
  // Per scene and per step.
  ASSERT_EQ(r.scenes.size(), 2u);
  EXPECT_EQ(r.scenes[0].scene, "A");
  EXPECT_NEAR(nyu(r.scenes[0]).semantic_label.mean_iou, 1.0, kEps);
  EXPECT_NEAR(nyu(r.scenes[1]).semantic_label.mean_iou, 0.0, kEps);
  EXPECT_NEAR(r.scenes[1].instance_transfer.mean, 0.0, kEps);
  ASSERT_EQ(r.steps.size(), 2u);
  EXPECT_EQ(r.steps[1].metrics.scene, "B");
  EXPECT_EQ(r.steps[1].metrics.k, 1);
}

TEST(Metrics, MovedObjectMetricIsRestrictedToChangedInstances) {
  // Step 1: floor (2,1) 500 correct; chair A (5,6) 200 moved, 100 correct + 100 none; chair B (5,7) 200
  // correct; table (7,5) 200 moved, predicted as new id 11. changed_since_0 = {6, 5, 42} (42 not in scan).
  ScanBuilder s1;
  s1.add(500, 2, 1, 2, 1).add(100, 5, 6, 5, 6).add(100, 5, 6, 0, N).add(200, 5, 7, 5, 7).add(200, 7, 5, 7, 11);
  // Step 2: chair A (5,6) 200 correct, changed = {6}.
  ScanBuilder s2;
  s2.add(500, 2, 1, 2, 1).add(200, 5, 6, 5, 6).add(200, 5, 7, 5, 7);
  // Step 3: no truth.
  std::vector<StepCounts> steps = {s1.count("s", 1, nullptr, std::vector<std::int32_t>{6, 5, 42}),
                                   s2.count("s", 2, nullptr, std::vector<std::int32_t>{6}), s2.count("s", 3)};
  const auto r = computeReport(steps);
  // Step 1 IoUs: floor 1, B 1, A 100/200 = 0.5, table 0. Whole scan (1 + 1 + 0.5 + 0) / 4 = 0.625;
  // moved (A, table) = (0.5 + 0) / 2 = 0.25.
  const auto& st1 = r.steps[0].metrics.instance_transfer;
  EXPECT_NEAR(st1.mean, 0.625, kEps);
  EXPECT_NEAR(st1.moved_mean, 0.25, kEps);
  EXPECT_EQ(st1.moved_instances, 2u);
  // Step 2: moved = A = 1. Step 3: no truth -> undefined.
  EXPECT_NEAR(r.steps[1].metrics.instance_transfer.moved_mean, 1.0, kEps);
  EXPECT_TRUE(std::isnan(r.steps[2].metrics.instance_transfer.moved_mean));
  // Overall: the mean over all three restricted instances (0.5 + 0 + 1) / 3 = 0.5, not the mean of the
  // step means (0.625).
  EXPECT_NEAR(r.overall.instance_transfer.moved_mean, 0.5, kEps);
  EXPECT_EQ(r.overall.instance_transfer.moved_instances, 3u);
  EXPECT_EQ(r.overall.instance_transfer.scans_with_truth, 2u);
  // Per-instance detail, sorted by id (1, 5, 6, 7): 5 and 6 flagged as changed, 1 and 7 not.
  ASSERT_EQ(r.steps[0].instances.size(), 4u);
  EXPECT_EQ(r.steps[0].instances[2].instance, 6);
  EXPECT_TRUE(r.steps[0].instances[2].changed);
  EXPECT_TRUE(r.steps[0].instances[1].changed);
  EXPECT_FALSE(r.steps[0].instances[3].changed);
}

TEST(Metrics, MovedObjectMetricHonoursEquivalences) {
  // Two moved chairs swapped, with "6 | 7" and "7 | 6": both credited -> moved mean 1.
  store::Equivalences eq;
  eq.groups = {{6, {7}}, {7, {6}}};
  const auto c = swappedChairs().count("s", 1, &eq, std::vector<std::int32_t>{6, 7});
  const auto s = scopeOf({c});
  EXPECT_NEAR(s.instance_transfer.moved_mean, 1.0, kEps);
  EXPECT_EQ(s.instance_transfer.moved_instances, 2u);
}

// A realistic scan: a few dozen instances of several classes, with boundary errors and fragments.
ScanBuilder noisyScan(std::uint32_t seed) {
  std::mt19937 rng(seed);
  ScanBuilder b;
  const std::int32_t classes[] = {1, 2, 3, 5, 5, 5, 7, 14, 39, 40, 13, 0};
  std::int32_t next_pred = 100;
  for (std::int32_t inst = 0; inst < 24; ++inst) {
    const std::int32_t c = classes[inst % 12];
    const std::int32_t gi = c == 0 ? N : inst;
    const std::size_t n = 60 + rng() % 400;
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t r = rng() % 100;
      std::int32_t pc = c, pi = gi == N ? N : inst;
      if (r < 5) {
        pc = 0, pi = N;  // a missed point
      } else if (r < 10) {
        pi = next_pred;  // a fragment
      } else if (r < 13) {
        pc = classes[rng() % 12], pi = (inst + 1) % 24;  // bleeding into a neighbour
      }
      b.add(1, c, gi, pc, pi);
    }
    ++next_pred;
  }
  return b;
}

void expectSameScope(const ScopeResult& x, const ScopeResult& y, bool instance_transfer) {
  auto same = [](double a, double b) { return (std::isnan(a) && std::isnan(b)) || a == b; };
  ASSERT_EQ(x.variants.size(), y.variants.size());
  for (std::size_t v = 0; v < x.variants.size(); ++v) {
    const auto &a = x.variants[v], &b = y.variants[v];
    EXPECT_TRUE(same(a.semantic_label.mean_iou, b.semantic_label.mean_iou));
    for (std::size_t i = 0; i < a.semantic_label.classes.size(); ++i)
      EXPECT_TRUE(same(a.semantic_label.classes[i].iou, b.semantic_label.classes[i].iou));
    EXPECT_TRUE(same(a.semantic_instance.ap, b.semantic_instance.ap));
    EXPECT_TRUE(same(a.semantic_instance.ap50, b.semantic_instance.ap50));
    EXPECT_TRUE(same(a.semantic_instance.ap25, b.semantic_instance.ap25));
    for (std::size_t i = 0; i < a.semantic_instance.classes.size(); ++i)
      for (std::size_t t = 0; t < a.semantic_instance.classes[i].ap_at.size(); ++t)
        EXPECT_TRUE(same(a.semantic_instance.classes[i].ap_at[t], b.semantic_instance.classes[i].ap_at[t]));
  }
  if (instance_transfer) {
    EXPECT_TRUE(same(x.instance_transfer.mean, y.instance_transfer.mean));
  }
}

TEST(Metrics, NoisyScanIsNeitherPerfectNorZero) {
  // Guards the invariance tests below against comparing two trivial results.
  const auto s = scopeOf(noisyScan(7));
  EXPECT_GT(nyu(s).semantic_label.mean_iou, 0.3);
  EXPECT_LT(nyu(s).semantic_label.mean_iou, 0.99);
  EXPECT_GT(nyu(s).semantic_instance.ap50, 0.3);
  EXPECT_LT(nyu(s).semantic_instance.ap, 0.99);
  EXPECT_GT(s.instance_transfer.mean, 0.3);
  EXPECT_LT(s.instance_transfer.mean, 0.99);
}

TEST(Metrics, RelabellingPredictedInstancesLeavesSemanticMetricsUnchanged) {
  // A consistent bijection on predicted ids (reversed, and shifted by 1000) changes neither Semantic Label
  // nor Semantic Instance (order of masks within a class only matters for pathological multi-matches),
  // while Instance Transfer, which needs the same ids, drops.
  const auto b = noisyScan(11);
  ScanBuilder r = b;
  for (auto& id : r.pi)
    if (id != N) id = 5000 - id;
  const auto s0 = scopeOf(b), s1 = scopeOf(r);
  expectSameScope(s0, s1, false);
  EXPECT_LT(s1.instance_transfer.mean, 0.05);
  EXPECT_GT(s0.instance_transfer.mean, 0.3);
}

TEST(Metrics, PermutingPointOrderChangesNothing) {
  const auto b = noisyScan(13);
  std::vector<std::size_t> perm(b.gc.size());
  std::iota(perm.begin(), perm.end(), 0);
  std::shuffle(perm.begin(), perm.end(), std::mt19937(5));
  ScanBuilder p;
  for (std::size_t i : perm) p.add(1, b.gc[i], b.gi[i], b.pc[i], b.pi[i]);
  store::Equivalences eq;
  eq.groups = {{3, {15}}, {15, {3}}};
  const auto c0 = b.count("s", 1, &eq, std::vector<std::int32_t>{3, 4}),
             c1 = p.count("s", 1, &eq, std::vector<std::int32_t>{3, 4});
  const auto s0 = scopeOf({c0}), s1 = scopeOf({c1});
  expectSameScope(s0, s1, true);
  EXPECT_EQ(s0.instance_transfer.moved_mean, s1.instance_transfer.moved_mean);
  ASSERT_EQ(c0.instances.size(), c1.instances.size());
  for (std::size_t i = 0; i < c0.instances.size(); ++i) EXPECT_EQ(c0.instances[i].iou, c1.instances[i].iou);
}

TEST(Metrics, CountStepRejectsBadInput) {
  std::vector<std::int32_t> a(3, 1), b(2, 1), bad = {0, -2, 0};
  EXPECT_THROW(countStep({a, a, a, b, nullptr, std::nullopt}), InvalidArgument);
  EXPECT_THROW(countStep({a, bad, a, a, nullptr, std::nullopt}), InvalidArgument);
  // An empty scan is fine: nothing to count, every metric undefined.
  std::vector<std::int32_t> none;
  const auto c = countStep({none, none, none, none, nullptr, std::nullopt});
  EXPECT_EQ(c.points, 0u);
  const auto s = scopeOf({c});
  EXPECT_TRUE(std::isnan(nyu(s).semantic_label.mean_iou));
  EXPECT_TRUE(std::isnan(s.instance_transfer.mean));
}

TEST(Metrics, JsonHasEveryScopeAndWritesUndefinedAsNull) {
  ScanBuilder b;
  b.add(200, 5, 6, 5, 6);
  std::vector<StepCounts> steps = {b.count("A", 1), b.count("A", 2)};
  const std::string j = toJson(computeReport(steps));
  EXPECT_NE(j.find("\"overall\""), std::string::npos);
  EXPECT_NE(j.find("\"scenes\""), std::string::npos);
  EXPECT_NE(j.find("\"steps\""), std::string::npos);
  EXPECT_NE(j.find("\"moved_mean\": null"), std::string::npos);
  EXPECT_NE(j.find("\"scannet\""), std::string::npos);
  EXPECT_EQ(j.find("NaN"), std::string::npos);
}

}  // namespace
}  // namespace rescan::eval
