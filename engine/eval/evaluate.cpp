// Dataset-level evaluation: reads each step's GT scan and prediction, reduces it with countStep, and
// pools the counts into the report (docs/eval_format.md). One step is in memory at a time.
#include "engine/eval/evaluate.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <set>
#include <system_error>

#include "engine/core/error.h"
#include "engine/core/text.h"
#include "engine/core/fs.h"
#include "engine/core/log.h"
#include "engine/io/ply.h"

namespace rescan::eval {
namespace stdfs = std::filesystem;
namespace {

bool isFile(const stdfs::path& p) {
  std::error_code ec;
  return stdfs::is_regular_file(p, ec);
}

PointCloud readLabelled(const stdfs::path& path, const char* what) {
  io::PlyReadParams rp;
  rp.require_labels = true;
  PointCloud c = io::readVertices(path.string(), rp);  // a labelled mesh (ScanNet's, a mesh scan's prediction): its vertices
  if (!c.hasClasses() || !c.hasInstances())
    throw IoError(path.string() + ": " + what + " has no class_idx / instance_idx labels");
  return c;
}

}  // namespace

stdfs::path predictionPath(const stdfs::path& predictions, const std::string& scene, int k) {
  const std::string name = scene + "_" + std::to_string(k) + ".ply";
  const stdfs::path flat = predictions / name;
  if (isFile(flat)) return flat;
  const stdfs::path nested = predictions / scene / name;
  if (isFile(nested)) return nested;
  const stdfs::path run = predictions / scene / "predictions" / name;  // `rescan run` / `batch` output
  if (isFile(run)) return run;
  throw IoError(flat.string() + ": missing prediction for scene " + scene + " step " + std::to_string(k) +
                " (also looked for " + nested.string() + " and " + run.string() + ")");
}

std::map<int, std::vector<std::int32_t>> loadChangedSince0(const stdfs::path& truth_json) {
  const std::string path = truth_json.string();
  const std::string text = fs::readFile(truth_json);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw IoError(path + ": not valid JSON (" + e.what() + ")");
  }
  std::map<int, std::vector<std::int32_t>> out;
  try {
    if (!j.is_object() || !j.contains("steps") || !j["steps"].is_array()) throw IoError(path + ": no \"steps\" array");
    for (const auto& step : j["steps"]) {
      if (!step.contains("k") || !step["k"].is_number_integer())
        throw IoError(path + ": a step without an integer \"k\"");
      const int k = step["k"].get<int>();
      if (!step.contains("changed_since_0") || !step["changed_since_0"].is_array())
        throw IoError(path + ": step " + std::to_string(k) + " has no \"changed_since_0\" array");
      std::vector<std::int32_t> ids;
      for (const auto& v : step["changed_since_0"]) {
        if (!v.is_number_integer() || v.get<std::int64_t>() < 0)
          throw IoError(path + ": step " + std::to_string(k) + ": changed_since_0 holds " + v.dump() +
                        ", not an instance id");
        ids.push_back(v.get<std::int32_t>());
      }
      if (!out.emplace(k, std::move(ids)).second) throw IoError(path + ": step " + std::to_string(k) + " listed twice");
    }
  } catch (const nlohmann::json::exception& e) {
    throw IoError(path + ": " + e.what());
  }
  return out;
}

std::vector<const store::Scene*> selectScenes(const store::Dataset& dataset, const std::vector<std::string>& names,
                                              bool require_usable) {
  std::vector<const store::Scene*> out;
  if (names.empty()) {
    for (const auto& s : dataset.scenes) out.push_back(&s);
  } else {
    std::set<std::string> seen;
    for (const auto& n : names) {
      const store::Scene* s = dataset.find(n);
      if (!s) throw InvalidArgument("scene " + text::quoted(n) + " is not in " + (dataset.root / "scene_list.txt").string());
      if (seen.insert(n).second) out.push_back(s);
    }
  }
  if (require_usable)
    for (const auto* s : out)
      if (!s->problem.empty()) throw IoError(s->problem);
  return out;
}

LoadedStep loadStep(const store::Scene& scene, const store::Step& step, const stdfs::path& predictions,
                    const std::map<int, std::vector<std::int32_t>>* changed, float position_tolerance) {
  LoadedStep s;
  s.gt_path = step.ply;
  s.pred_path = predictionPath(predictions, scene.name, step.k);
  s.gt = readLabelled(s.gt_path, "ground truth");
  s.pred = readLabelled(s.pred_path, "prediction");
  if (s.pred.size() != s.gt.size())
    throw IoError(s.pred_path.string() + ": " + std::to_string(s.pred.size()) + " points, but its ground truth " +
                  s.gt_path.string() + " has " + std::to_string(s.gt.size()) +
                  " (predictions are per GT point, in GT order)");
  if (step.equivalences) s.equivalences = store::loadEquivalences(*step.equivalences);
  if (changed) {
    auto it = changed->find(step.k);
    if (it == changed->end())
      throw IoError((scene.truth ? scene.truth->string() : scene.name + "/truth.json") + ": no entry for step " +
                    std::to_string(step.k));
    s.changed = it->second;
  }
  if (position_tolerance > 0.f) {
    const float tol2 = position_tolerance * position_tolerance;
    std::size_t off = 0;
    for (std::size_t i = 0; i < s.gt.size(); ++i)
      if (!((s.gt.positions[i] - s.pred.positions[i]).squaredNorm() <= tol2)) ++off;
    if (off > 0)
      log::warn(s.pred_path.string(), ": ", off, " of ", s.gt.size(), " points lie more than ", position_tolerance,
                " m from the GT point of the same index; is the prediction in GT point order?");
  }
  return s;
}

namespace {

// DatasetEvalParams::sequence_equivalences: every step's lines of the scene united, base -> the ids listed
// for it at any step (first-listed order).
store::Equivalences unitedEquivalences(const store::Scene& scene) {
  store::Equivalences united;
  for (const store::Step& step : scene.steps) {
    if (!step.equivalences) continue;
    for (const auto& [base, eq] : store::loadEquivalences(*step.equivalences).groups) {
      std::vector<std::int32_t>& to = united.groups[base];
      for (const std::int32_t e : eq)
        if (e != base && std::find(to.begin(), to.end(), e) == to.end()) to.push_back(e);
    }
  }
  return united;
}

}  // namespace

EvalReport evaluateDataset(const stdfs::path& dataset_root, const stdfs::path& predictions,
                           const DatasetEvalParams& params) {
  const store::Dataset dataset = store::openDataset(dataset_root, store::SceneProblems::kRecord);
  const auto scenes = selectScenes(dataset, params.scenes);
  std::size_t total = 0;
  const auto evaluated = [&](const store::Step& step) {
    return step.k > 0 && (params.last_step < 0 || step.k <= params.last_step);  // t0 is given, not predicted
  };
  for (const auto* s : scenes)
    for (const store::Step& step : s->steps) total += evaluated(step);

  std::vector<StepCounts> counts;
  counts.reserve(total);
  std::size_t done = 0;
  for (const store::Scene* scene : scenes) {
    std::optional<std::map<int, std::vector<std::int32_t>>> changed;
    if (params.use_truth && scene->truth) changed = loadChangedSince0(*scene->truth);
    std::optional<std::map<int, TruthChanges>> truth_changes;  // read once the first step record turns up
    std::optional<std::map<std::int32_t, std::int32_t>> prev_map;  // uid -> GT instance in the previous scan
    int prev_k = 0;
    std::optional<store::Equivalences> united;
    if (params.sequence_equivalences) united = unitedEquivalences(*scene);
    for (const store::Step& step : scene->steps) {
      if (!evaluated(step)) continue;
      ++done;
      if (params.progress)
        params.progress("eval: " + scene->name + " step " + std::to_string(step.k) + " (" + std::to_string(done) + "/" +
                        std::to_string(total) + ")");
      LoadedStep s = loadStep(*scene, step, predictions, changed ? &*changed : nullptr, params.position_tolerance);
      if (united) s.equivalences = *united;
      StepLabels labels{s.gt.class_id,
                        s.gt.instance_id,
                        s.pred.class_id,
                        s.pred.instance_id,
                        s.equivalences ? &*s.equivalences : nullptr,
                        s.changed};
      counts.push_back(countStep(labels, scene->name, step.k));
      if (params.use_truth && params.score_changes && scene->truth) {
        std::map<std::int32_t, std::int32_t> now = uidToGtInstance(s.pred.instance_id, s.gt.instance_id);
        if (const std::optional<stdfs::path> record = stepRecordPath(predictions, scene->name, step.k)) {
          if (!truth_changes) truth_changes = loadTruthChanges(*scene->truth, params.change_truth);
          auto t = truth_changes->find(step.k);
          if (t == truth_changes->end()) throw IoError(scene->truth->string() + ": no entry for step " + std::to_string(step.k));
          // step 1: model uids are the instance ids of the labelled scan 0 (identity)
          const auto* before = step.k == 1 ? nullptr : (prev_map && prev_k == step.k - 1 ? &*prev_map : nullptr);
          const std::vector<ReportedChange> reported = loadReportedChanges(*record, /*keep_unchanged=*/true);
          counts.back().changes = scoreChanges(reported, now, before, t->second);  // unchanged entries score nothing
          counts.back().changes->checks = checkChanges(reported, now, before, t->second);
        }
        prev_map = std::move(now);
      }
      prev_k = step.k;
    }
  }
  if (counts.empty())
    throw IoError(dataset_root.string() + ": no step k >= 1 to evaluate (every scene has only step 0)");
  MetricParams mp = params.metrics;
  mp.classes = dataset.classes;
  EvalReport report = computeReport(counts, mp);
  report.sequence_equivalences = params.sequence_equivalences;
  return report;
}

}  // namespace rescan::eval
