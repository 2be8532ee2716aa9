#pragma once
// Evaluating a folder of predictions against a dataset's ground truth (docs/eval_format.md).
// Every step k >= 1 of every (selected) scene is evaluated; step 0 is the given input and never read
// from the predictions. A prediction is <predictions>/<scene>_<k>.ply, or
// <predictions>/<scene>/<scene>_<k>.ply, or <predictions>/<scene>/predictions/<scene>_<k>.ply, with one point per GT point in GT order (reference layout:
// class_idx, instance_idx; 1024 = no instance).
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "engine/core/point_cloud.h"
#include "engine/eval/metrics.h"
#include "engine/store/dataset.h"

namespace rescan::eval {

// Called with one line per step ("scene_3 step 2 (5/12)") so a CLI can show progress on stderr.
using ProgressFn = std::function<void(const std::string&)>;

struct DatasetEvalParams {
  MetricParams metrics;             // variants and min_region_size; class names come from the dataset
  std::vector<std::string> scenes;  // evaluate only these scenes (empty: every scene of scene_list.txt)
  bool use_truth = true;            // read <scene>/truth.json for the moved-object metric when present
  // With truth.json, also score the change report of each step whose step record lies beside the
  // predictions (stepRecordPath, changes.h); `change_truth` decides which true moves count.
  bool score_changes = true;
  TruthChangeParams change_truth;
  int last_step = -1;               // evaluate only steps 1..last_step of each scene (-1: every step)
  // Warn (never fail) when prediction points lie more than this far from the GT point of the same
  // index, a sign of a prediction written in another point order. Metres; <= 0 disables the check.
  float position_tolerance = 0.01f;
  // Not the paper's metric (docs/eval_format.md, "Equivalences"): each step's equivalence lines united
  // over the scene's steps, so an interchangeable copy keeps its credit after the other left the room.
  bool sequence_equivalences = false;
  ProgressFn progress;
};

// The metrics of the predictions in `predictions` for the dataset at `dataset_root`.
// Throws IoError naming the file for: a missing prediction of a step, an unreadable or malformed PLY,
// a prediction or GT file without class/instance labels, a prediction whose point count differs from its
// GT scan, a malformed equivalence file or truth.json, a truth.json without an entry for an evaluated step.
// A malformed step record or truth.json change list also throws IoError naming the file.
// Throws InvalidArgument for a --scene name that is not in the dataset.
EvalReport evaluateDataset(const std::filesystem::path& dataset_root, const std::filesystem::path& predictions,
                           const DatasetEvalParams& params = {});

// The prediction file of step k of `scene`, the first that exists of <predictions>/<scene>_<k>.ply,
// <predictions>/<scene>/<scene>_<k>.ply and <predictions>/<scene>/predictions/<scene>_<k>.ply (the layout
// `rescan run` and `rescan batch` write). Throws IoError naming the first when none does.
std::filesystem::path predictionPath(const std::filesystem::path& predictions, const std::string& scene, int k);

// `changed_since_0` of every step of a truth.json (docs/truth_format.md), by k. Throws IoError naming the
// file when it cannot be read or parsed, or a step lacks `k` or `changed_since_0`.
std::map<int, std::vector<std::int32_t>> loadChangedSince0(const std::filesystem::path& truth_json);

// The scenes to process: all of them when `names` is empty, else the named ones in the given order.
// Throws InvalidArgument naming a scene that the dataset does not list, and (when `require_usable`) the
// IoError of the first chosen scene with a problem (Scene::problem: its folder or steps are broken), so a
// dataset opened with SceneProblems::kRecord fails only for the scenes asked for.
std::vector<const store::Scene*> selectScenes(const store::Dataset& dataset, const std::vector<std::string>& names,
                                              bool require_usable = true);

// One step's GT and prediction, read and checked as evaluateDataset does.
struct LoadedStep {
  std::filesystem::path gt_path, pred_path;
  PointCloud gt, pred;  // both with class_id and instance_id
  std::optional<store::Equivalences> equivalences;
  std::optional<std::vector<std::int32_t>> changed;  // when the scene has truth.json
};
// `changed` = the scene's loadChangedSince0() result, or nullptr when it has no truth.json (or it is not
// used). Throws as evaluateDataset.
LoadedStep loadStep(const store::Scene& scene, const store::Step& step, const std::filesystem::path& predictions,
                    const std::map<int, std::vector<std::int32_t>>* changed, float position_tolerance = 0.01f);

}  // namespace rescan::eval
