#pragma once
// Rescan's evaluation metrics (paper section 5 "Metrics"; docs/eval_format.md) over plain per-point label
// arrays, index aligned with the ground-truth scan:
//   Semantic Label      one class confusion matrix over all points of all evaluated scans (ScanNet
//                       evaluate_semantic_label): GT classes outside the variant ignored, a prediction
//                       outside it is a miss; IoU_c = TP / (TP + FP + FN); mean over classes whose IoU is
//                       defined (TP + FP + FN > 0).
//   Semantic Instance   ScanNet evaluate_semantic_instance AP, pooled over all evaluated scans.
//   Instance Transfer   per scan, confusion over instance values (instance + 1, 0 = none), classes ignored,
//                       equivalence swaps; IoU per GT instance; mean per scan; mean over scans.
//   Moved-object        the Instance Transfer IoU of the GT instances listed in truth.json's
//   Instance Transfer   `changed_since_0` of the step; mean over all such instances of all steps; also
//                       by the instance's size in that scan (< 300, 300-3000, > 3000 GT points).
//   Unlabelled and      the share of GT points with an instance that the prediction leaves without one,
//   wrong-instance rate and that it gives another instance's id (after the equivalence swaps).
//   Change report       the step record's moved / disappeared / appeared against truth.json (changes.h).
//
// Evaluation is two-phase so that a whole dataset never has to be in memory: countStep() reduces one scan
// to small histograms (StepCounts); computeReport() turns any number of them into the metrics.
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "engine/core/class_table.h"
#include "engine/core/point_cloud.h"
#include "engine/eval/changes.h"
#include "engine/store/dataset.h"

namespace rescan::eval {

inline constexpr double kUndefined = std::numeric_limits<double>::quiet_NaN();

// The classes one benchmark variant evaluates. Sorted, unique ids.
struct ClassVariant {
  std::string name;                    // "nyu40" or "scannet"
  std::vector<std::int32_t> semantic;  // Semantic Label classes
  std::vector<std::int32_t> instance;  // Semantic Instance classes
};
// The paper's variant: NYU40 ids 1..40 (wall and floor included) for both metrics.
ClassVariant nyu40Variant();
// ScanNet benchmark: 20 semantic classes (1 2 3 4 5 6 7 8 9 10 11 12 14 16 24 28 33 34 36 39) and the
// 18 instance classes (the same without wall 1 and floor 2).
ClassVariant scannetVariant();
// "nyu40" | "scannet" -> that variant; "all" -> both. Throws InvalidArgument otherwise.
std::vector<ClassVariant> variantsByName(std::string_view name);

// IoU thresholds of ScanNet's instance evaluation, computed exactly as its numpy code does
// (np.arange(0.5, 0.95, 0.05): 0.50, 0.55, ..., 0.90, nine values; 0.95 is not included), so that
// `IoU > threshold` decides identically at the boundaries. "AP" is the mean over these nine.
std::vector<double> scannetApOverlaps();
inline constexpr double kAp25Overlap = 0.25;

struct MetricParams {
  std::vector<ClassVariant> variants = {nyu40Variant(), scannetVariant()};
  std::uint64_t min_region_size = 100;       // points; smaller GT instances and predicted masks are dropped
  ClassTable classes = ClassTable::nyu40();  // names for the result tables only
};

// One evaluated scan. All four arrays have one entry per GT point, in GT order.
// Instance ids are raw (0-based) or kNoInstance (-1); class ids are NYU40 (0 = unlabelled).
struct StepLabels {
  std::span<const std::int32_t> gt_class;
  std::span<const std::int32_t> gt_instance;
  std::span<const std::int32_t> pred_class;
  std::span<const std::int32_t> pred_instance;
  const store::Equivalences* equivalences = nullptr;  // interchangeable GT instances of this step
  // GT instances changed since step 0 (truth.json `changed_since_0`); nullopt = not known (real data).
  std::optional<std::vector<std::int32_t>> changed;
};

// Instance Transfer result of one GT instance of one scan.
struct InstanceIoU {
  std::int32_t instance = 0;  // raw GT instance id
  std::int32_t class_id = 0;  // majority GT class of its points (for display; the metric ignores it)
  std::int32_t credited = 0;  // raw predicted id whose points count as TP (differs when an
                              // equivalence swapped another interchangeable id into place)
  std::uint64_t gt_points = 0;
  std::uint64_t tp = 0, fp = 0, fn = 0;
  std::uint64_t unlabelled = 0;  // of its GT points, those predicted without an instance (part of fn)
  double iou = 0.0;      // tp / (tp + fp + fn)
  bool changed = false;  // listed in changed_since_0 of this step
};

// One scan reduced to what the metrics need (a few kilobytes).
struct ClassPairCount {
  std::int32_t gt_class = 0, pred_class = 0;
  std::uint64_t count = 0;
};
// A GT instance in ScanNet's sense: the points sharing one export id 1000*class + (instance + 1).
// instance == kNoInstance is the class's points without an instance (id 1000*class), which ScanNet's
// script treats like any other instance; kept for fidelity to it.
struct GtSegment {
  std::int32_t class_id = 0;
  std::int32_t instance = kNoInstance;
  std::uint64_t points = 0;
};
// A predicted instance: every point with that predicted instance id, labelled with the majority predicted
// class of those points (ties: the smaller id). Confidence is 1.0: Rescan predictions carry none.
struct PredMask {
  std::int32_t instance = 0;
  std::int32_t class_id = 0;
  std::uint64_t points = 0;
  double confidence = 1.0;
};
struct MaskOverlap {
  std::uint32_t mask = 0;     // index into StepCounts::masks
  std::uint32_t segment = 0;  // index into StepCounts::segments
  std::uint64_t count = 0;    // > 0
};
struct StepCounts {
  std::string scene;
  int k = 0;
  std::uint64_t points = 0;
  std::vector<ClassPairCount> classes;  // sorted by (gt_class, pred_class)
  std::vector<GtSegment> segments;      // sorted by (class_id, instance), i.e. by ScanNet export id
  std::vector<PredMask> masks;          // sorted by instance
  std::vector<MaskOverlap> overlaps;    // sorted by (mask, segment)
  std::vector<InstanceIoU> instances;   // GT instances (id >= 0), sorted by id
  bool has_changed = false;             // StepLabels::changed was given
  std::optional<StepChangeCounts> changes;  // the change report scored (set by the caller; changes.h)
};

// Reduces one scan. Throws InvalidArgument when the four arrays differ in size or an instance id is
// below kNoInstance.
StepCounts countStep(const StepLabels& labels, std::string scene = "", int k = 0);

// ScanNet's average precision from its precision-recall curve (evaluate_semantic_instance.py):
// `detections` are the scored TP/FP entries, `hard_false_negatives` the unmatched GT instances.
// Thresholds are the distinct scores; an artificial point (recall 0, precision 1) closes the curve and
// the area is taken with the trapezoid-like [-0.5, 0, 0.5] step widths. With one score for every
// detection this is r (1 + p) / 2. Returns 0 for no detections.
struct Detection {
  double score = 1.0;
  bool true_positive = false;
};
double averagePrecision(std::span<const Detection> detections, std::uint64_t hard_false_negatives);

// ---- Results. Every value in [0, 1], higher is better; kUndefined (NaN) where not defined. ----

struct ClassIoU {
  std::int32_t class_id = 0;
  std::string name;
  std::uint64_t tp = 0, fp = 0, fn = 0;
  double iou = kUndefined;  // undefined when tp + fp + fn == 0 (class neither in GT nor predicted)
};
struct SemanticLabelResult {
  double mean_iou = kUndefined;  // over classes with a defined IoU
  std::size_t classes_counted = 0;
  std::vector<ClassIoU> classes;  // every class of the variant, ascending id
};

struct ClassAp {
  std::int32_t class_id = 0;
  std::string name;
  std::size_t gt_instances = 0;    // GT instances with >= min_region_size points
  std::size_t pred_instances = 0;  // predicted masks with >= min_region_size points
  std::vector<double> ap_at;       // AP per threshold of SemanticInstanceResult::overlaps
  double ap = kUndefined;          // mean over the nine thresholds 0.50..0.90
  double ap50 = kUndefined;
  double ap25 = kUndefined;  // all undefined when the class has no (large enough) GT instance
};
struct SemanticInstanceResult {
  double ap = kUndefined, ap50 = kUndefined, ap25 = kUndefined;  // means over classes that have GT
  std::size_t classes_counted = 0;
  std::vector<double> overlaps;  // scannetApOverlaps() then 0.25
  std::vector<ClassAp> classes;  // every instance class of the variant, ascending id
};

struct VariantResult {
  std::string variant;
  SemanticLabelResult semantic_label;
  SemanticInstanceResult semantic_instance;
};

// Moved-object Instance Transfer of the changed instances of one size class.
struct SizeBin {
  std::uint64_t min_points = 0, max_points = 0;  // GT points of the instance in that scan: [min, max)
  double moved_mean = kUndefined;
  std::size_t moved_instances = 0;
};
// The size classes: fewer than 300 points, 300-3000, more than 3000 (min_points, max_points).
inline constexpr std::uint64_t kSizeBinEdges[4] = {0, 300, 3001, std::numeric_limits<std::uint64_t>::max()};

struct InstanceTransferResult {
  double mean = kUndefined;   // mean over scans of the per-scan mean IoU over GT instances
  std::size_t scans = 0;      // scans that have at least one GT instance (others are skipped)
  std::size_t instances = 0;  // GT instances of those scans
  // Moved-object Instance Transfer: mean of the per-instance IoU over all GT instances in
  // changed_since_0, pooled over every step of the scope (an instance mean, not a mean of step means).
  double moved_mean = kUndefined;
  std::size_t moved_instances = 0;
  std::size_t scans_with_truth = 0;
  std::vector<SizeBin> moved_by_size;  // the three classes of kSizeBinEdges
  // Pooled over the GT points with an instance of every scan of the scope (lower is better):
  std::uint64_t labelled_points = 0;   // GT points with an instance
  std::uint64_t unlabelled_points = 0, wrong_points = 0;
  double unlabelled_rate = kUndefined;      // unlabelled_points / labelled_points
  double wrong_instance_rate = kUndefined;  // wrong_points / labelled_points (another instance's id)
};

// Precision and recall of one kind of change over a scope.
struct ChangeScore {
  ChangeCounts counts;
  double precision = kUndefined;  // correct / reported; undefined when nothing was reported
  double recall = kUndefined;     // correct / truth; undefined when nothing changed that way
};
struct ChangeReportResult {
  std::size_t scans = 0;  // scans of the scope whose change report was scored
  ChangeScore moved, disappeared, appeared;
  ChangeScore all;        // the three kinds pooled
};

// The metrics of one scope: the whole evaluation, one scene, or one step.
struct ScopeResult {
  std::string scene;  // empty for the overall scope
  int k = -1;         // step, or -1 for scene / overall scopes
  std::size_t scans = 0;
  std::uint64_t points = 0;
  std::vector<VariantResult> variants;  // in MetricParams::variants order
  InstanceTransferResult instance_transfer;
  ChangeReportResult change_report;
};

struct StepResult {
  ScopeResult metrics;
  std::vector<InstanceIoU> instances;
  std::vector<ChangeCheck> change_checks;  // the change report beside the truth (changes.h), when scored
};

struct EvalReport {
  std::uint64_t min_region_size = 100;
  bool sequence_equivalences = false;  // equivalences united over each scene's steps (DatasetEvalParams)
  ScopeResult overall;
  std::vector<ScopeResult> scenes;  // in first-appearance order of the steps
  std::vector<StepResult> steps;    // in the given order
  std::vector<ScopeResult> by_step; // step k pooled over every scene (scene empty, k set), ascending k
};

// The metrics over `steps` (pooled as described at the top), per scene, per step and per step index.
EvalReport computeReport(std::span<const StepCounts> steps, const MetricParams& params = {});
// The metrics of one scope only (no per-scene / per-step breakdown).
ScopeResult computeScope(std::span<const StepCounts> steps, const MetricParams& params = {});

// Every number of the report as JSON (NaN written as null). `indent` < 0: one line.
std::string toJson(const EvalReport& report, int indent = 2);

}  // namespace rescan::eval
