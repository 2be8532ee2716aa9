#pragma once
// The change report scored against the truth (docs/eval_format.md "Change report"): what a step record
// says moved, disappeared or appeared since the previous step, against what truth.json says did.
// Reported objects are model uids; each is matched to the GT instance that holds most of the points the
// prediction gives that uid (in the scan of step k for moved and appeared objects, in the scan of step
// k-1 for disappeared ones). Precision = correct / reported, recall = correct / truth, per kind.
#include <cstdint>
#include <filesystem>
#include <map>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "engine/core/motion.h"

namespace rescan::eval {

// kSeen: a new object where the previous scan did not look; like kUnchanged, no claim of a change.
enum class ReportedKind { kMoved, kDisappeared, kAppeared, kUnchanged, kSeen };
std::string_view reportedKindName(ReportedKind kind);  // "moved", "disappeared", "appeared", "unchanged", "seen"

// One entry of a step record's `changes` (unchanged entries are kept only when asked for).
struct ReportedChange {
  std::int32_t uid = 0;
  ReportedKind kind = ReportedKind::kMoved;
  std::int32_t class_id = 0;
  double distance = 0.0, yaw_deg = 0.0;  // as the record says
  std::optional<FloorPlace> from, to;    // absent in records written before these fields
};

// One GT instance's change from step k-1 to step k in truth.json, with its poses there (the template's
// origin: on the floor below the footprint centre; yaw of the whole pose, not relative to step 0).
struct TruthChange {
  std::int32_t instance = 0;
  std::int32_t class_id = 0;
  ReportedKind kind = ReportedKind::kMoved;  // kUnchanged: moved, swapped or carried within the tolerance
  double distance = 0.0;                     // truth.json's x-z distance
  double yaw_deg = 0.0;                      // signed, from the two poses, in (-180, 180]
  std::optional<FloorPlace> from, to;        // pose in step k-1 (not for new), in step k (not for removed)
};

// GT instances that changed from step k-1 to step k (annotated objects only: class > 0). Sorted, unique.
struct TruthChanges {
  std::vector<std::int32_t> moved;        // moved, swapped or carried by more than the tolerance
  std::vector<std::int32_t> disappeared;  // removed (with what rested on them)
  std::vector<std::int32_t> appeared;     // new
  std::vector<TruthChange> details;       // every annotated change record of the step, by instance
};

struct TruthChangeParams {
  // A true move within it is "unchanged": the engine's own tolerance (engine/core/motion.h), so that the
  // truth and the report say "moved" alike.
  MotionTolerance moved;
};

// One line of the change report set beside the truth (docs/eval_format.md "Change report"): what the engine
// said of an object and what truth.json says happened to the GT instance it is matched to.
struct ChangeCheck {
  enum class Verdict { kOk, kMissed, kFalse, kWrongKind };
  Verdict verdict = Verdict::kOk;
  std::int32_t uid = -1;       // the model uid (-1: no reported object is matched to the instance)
  std::int32_t instance = -1;  // the GT instance (-1: the uid matches none)
  std::int32_t class_id = 0;   // the truth's class where there is one, else the engine's
  std::optional<ReportedChange> engine;  // absent for a true change no reported object is matched to
  std::optional<TruthChange> truth;      // absent when truth.json lists no change of the instance
};
std::string_view verdictName(ChangeCheck::Verdict v);  // "ok", "missed", "false", "wrong kind"
// A change's "from" / "to" in step records and reports: {"x", "z", "yaw_deg"}; floorPlaceIn reads entry[key]
// (nullopt when the entry has no `key`: records before these fields) and throws nlohmann::json's exceptions
// when it is malformed.
nlohmann::json floorPlaceJson(const FloorPlace& place);
std::optional<FloorPlace> floorPlaceIn(const nlohmann::json& entry, const char* key);

// {"verdict", "uid", "instance", "class", "engine"?: SIDE, "truth"?: SIDE}, SIDE = {"change", "distance",
// "yaw_deg", "from"?: {"x", "z", "yaw_deg"}, "to"?: ...} (docs/eval_format.md).
nlohmann::json changeCheckJson(const ChangeCheck& check);

// The side-by-side list of one step: each reported change (ok: the truth changed that way; wrong kind: it
// changed another way; false: it did not change, or the uid matches no GT instance), each object the
// engine reported unchanged that truly changed (missed) and each true change of an instance no reported
// object is matched to (missed). Uids are matched as in scoreChanges; `reported` should hold the unchanged
// entries too (loadReportedChanges with keep_unchanged). In report order, then the unmatched true changes by
// instance.
std::vector<ChangeCheck> checkChanges(std::span<const ReportedChange> reported, const std::map<std::int32_t, std::int32_t>& now,
                                      const std::map<std::int32_t, std::int32_t>* before, const TruthChanges& truth);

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
  std::vector<ChangeCheck> checks;  // the step's side-by-side list (checkChanges); not pooled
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

// The changes of a step record (docs/run_format.md), `unchanged` and `seen` entries left out unless
// `keep_unchanged`.
// Throws IoError naming the file when it cannot be read or parsed, or an entry lacks `uid` or has an
// unknown `change`.
std::vector<ReportedChange> loadReportedChanges(const std::filesystem::path& step_json, bool keep_unchanged = false);

// The step record of step k of `scene` beside its predictions: <predictions>/<scene>/steps/<scene>_<k>.json
// or <predictions>/steps/<scene>_<k>.json, the first that exists; nullopt when neither does (predictions
// of a method that writes no change report, such as the no-motion baseline).
std::optional<std::filesystem::path> stepRecordPath(const std::filesystem::path& predictions, const std::string& scene, int k);

}  // namespace rescan::eval
