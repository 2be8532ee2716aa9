#pragma once
// The change report scored against the truth (docs/eval_format.md "Change report"): what a step record
// says moved, disappeared or appeared since the previous step, against what truth.json says did.
// Reported objects are model uids; each is matched to the GT instance that holds most of the points the
// prediction gives that uid (in the scan of step k for moved and appeared objects, in the scan of step
// k-1 for disappeared ones). Precision = correct / reported, recall = correct / truth, per kind.
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <span>
#include <vector>

namespace rescan::eval {

enum class ReportedKind { kMoved, kDisappeared, kAppeared };

// One entry of a step record's `changes` (unchanged entries are not kept).
struct ReportedChange {
  std::int32_t uid = 0;
  ReportedKind kind = ReportedKind::kMoved;
};

// GT instances that changed from step k-1 to step k (annotated objects only: class > 0). Sorted, unique.
struct TruthChanges {
  std::vector<std::int32_t> moved;        // moved, swapped or carried by more than the thresholds
  std::vector<std::int32_t> disappeared;  // removed (with what rested on them)
  std::vector<std::int32_t> appeared;     // new
};

struct TruthChangeParams {
  double min_distance = 0.03;  // metres on the floor: a smaller move is "unchanged" (the engine's own tolerance)
  double min_yaw_deg = 5.0;    // degrees about +Y: likewise
};

// Counts of one kind over a scope.
struct ChangeCounts {
  std::uint64_t reported = 0;  // changes the report lists
  std::uint64_t correct = 0;   // of those, matched to a GT instance that changed that way (each GT instance once)
  std::uint64_t truth = 0;     // GT instances that changed that way
  ChangeCounts& operator+=(const ChangeCounts& o) {
    reported += o.reported, correct += o.correct, truth += o.truth;
    return *this;
  }
};
struct StepChangeCounts {
  ChangeCounts moved, disappeared, appeared;
  StepChangeCounts& operator+=(const StepChangeCounts& o) {
    moved += o.moved, disappeared += o.disappeared, appeared += o.appeared;
    return *this;
  }
};

// uid -> the GT instance holding most of the points predicted with that uid (ties: the smaller id; GT
// points without an instance do not vote, so a uid only on unannotated points has no entry). Arrays are
// index aligned; throws InvalidArgument when their sizes differ.
std::map<std::int32_t, std::int32_t> uidToGtInstance(std::span<const std::int32_t> pred_instance,
                                                     std::span<const std::int32_t> gt_instance);

// Scores one step. `now` maps uids in scan k, `before` in scan k-1 (nullptr: identity, as for step 1,
// whose model uids are the instance ids of the labelled scan 0). A reported change whose uid has no GT
// instance, or whose GT instance did not change that way, or was already credited, is a false one.
StepChangeCounts scoreChanges(std::span<const ReportedChange> reported, const std::map<std::int32_t, std::int32_t>& now,
                              const std::map<std::int32_t, std::int32_t>* before, const TruthChanges& truth);

// The truth of every step k >= 1 of a truth.json (docs/truth_format.md), by k. Throws IoError naming the
// file when it cannot be read or parsed or a change names an instance its step does not list.
std::map<int, TruthChanges> loadTruthChanges(const std::filesystem::path& truth_json, const TruthChangeParams& params = {});

// The changes of a step record (docs/run_format.md), `unchanged` entries left out. Throws IoError naming
// the file when it cannot be read or parsed, or an entry lacks `uid` or has an unknown `change`.
std::vector<ReportedChange> loadReportedChanges(const std::filesystem::path& step_json);

// The step record of step k of `scene` beside its predictions: <predictions>/<scene>/steps/<scene>_<k>.json
// or <predictions>/steps/<scene>_<k>.json, the first that exists; nullopt when neither does (predictions
// of a method that writes no change report, such as the no-motion baseline).
std::optional<std::filesystem::path> stepRecordPath(const std::filesystem::path& predictions, const std::string& scene, int k);

}  // namespace rescan::eval
