// The change report scored against the truth (changes.h).
#include "engine/eval/changes.h"

#include <algorithm>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <system_error>

#include "engine/core/error.h"
#include "engine/core/fs.h"
#include "engine/core/point_cloud.h"

namespace rescan::eval {
namespace stdfs = std::filesystem;
namespace {

nlohmann::json parseFile(const stdfs::path& path) {
  const std::string text = fs::readFile(path);
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw IoError(path.string() + ": not valid JSON (" + e.what() + ")");
  }
}

void sortUnique(std::vector<std::int32_t>& v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
}

ChangeCounts scoreKind(std::span<const ReportedChange> reported, ReportedKind kind, const std::map<std::int32_t, std::int32_t>& map,
                       bool identity, const std::vector<std::int32_t>& truth) {
  ChangeCounts c;
  c.truth = truth.size();
  std::set<std::int32_t> credited;
  for (const ReportedChange& r : reported) {
    if (r.kind != kind) continue;
    ++c.reported;
    std::int32_t gt = kNoInstance;
    if (identity) {
      gt = r.uid;
    } else if (auto it = map.find(r.uid); it != map.end()) {
      gt = it->second;
    }
    if (gt != kNoInstance && std::binary_search(truth.begin(), truth.end(), gt) && credited.insert(gt).second) ++c.correct;
  }
  return c;
}

}  // namespace

std::map<std::int32_t, std::int32_t> uidToGtInstance(std::span<const std::int32_t> pred_instance, std::span<const std::int32_t> gt_instance) {
  if (pred_instance.size() != gt_instance.size())
    throw InvalidArgument("uidToGtInstance: " + std::to_string(pred_instance.size()) + " predicted and " +
                          std::to_string(gt_instance.size()) + " GT labels");
  std::map<std::int32_t, std::map<std::int32_t, std::uint64_t>> votes;
  for (std::size_t i = 0; i < pred_instance.size(); ++i)
    if (pred_instance[i] != kNoInstance && gt_instance[i] != kNoInstance) ++votes[pred_instance[i]][gt_instance[i]];
  std::map<std::int32_t, std::int32_t> out;
  for (const auto& [uid, by_gt] : votes) {
    std::uint64_t best = 0;
    for (const auto& [g, n] : by_gt)
      if (n > best) best = n, out[uid] = g;  // ascending ids: ties keep the smaller
  }
  return out;
}

StepChangeCounts scoreChanges(std::span<const ReportedChange> reported, const std::map<std::int32_t, std::int32_t>& now,
                              const std::map<std::int32_t, std::int32_t>* before, const TruthChanges& truth) {
  StepChangeCounts s;
  s.moved = scoreKind(reported, ReportedKind::kMoved, now, false, truth.moved);
  s.appeared = scoreKind(reported, ReportedKind::kAppeared, now, false, truth.appeared);
  s.disappeared = scoreKind(reported, ReportedKind::kDisappeared, before ? *before : now, before == nullptr, truth.disappeared);
  return s;
}

std::map<int, TruthChanges> loadTruthChanges(const stdfs::path& truth_json, const TruthChangeParams& params) {
  const std::string path = truth_json.string();
  const nlohmann::json j = parseFile(truth_json);
  std::map<int, TruthChanges> out;
  try {
    if (!j.is_object() || !j.contains("steps") || !j["steps"].is_array()) throw IoError(path + ": no \"steps\" array");
    std::map<std::int32_t, std::int32_t> prev_class;  // instance -> class in step k-1
    for (const auto& step : j["steps"]) {
      if (!step.contains("k") || !step["k"].is_number_integer()) throw IoError(path + ": a step without an integer \"k\"");
      const int k = step["k"].get<int>();
      std::map<std::int32_t, std::int32_t> cls;
      for (const auto& o : step.value("objects", nlohmann::json::array())) cls[o.at("instance").get<std::int32_t>()] = o.at("class").get<std::int32_t>();
      if (k > 0) {
        TruthChanges t;
        for (const auto& c : step.value("changes", nlohmann::json::array())) {
          const std::int32_t id = c.at("instance").get<std::int32_t>();
          const std::string type = c.at("type").get<std::string>();
          const auto& classes = type == "removed" ? prev_class : cls;
          auto it = classes.find(id);
          if (it == classes.end())
            throw IoError(path + ": step " + std::to_string(k) + ": change of instance " + std::to_string(id) + " (" + type +
                          ") that the step" + (type == "removed" ? " before" : "") + " does not list");
          if (it->second == 0) continue;  // unannotated clutter: no instance in the scans
          if (type == "moved" || type == "swapped" || type == "carried") {
            if (c.value("distance", 0.0) > params.min_distance || c.value("yaw_deg", 0.0) > params.min_yaw_deg) t.moved.push_back(id);
          } else if (type == "removed") {
            t.disappeared.push_back(id);
          } else if (type == "new") {
            t.appeared.push_back(id);
          } else {
            throw IoError(path + ": step " + std::to_string(k) + ": unknown change type '" + type + "'");
          }
        }
        sortUnique(t.moved);
        sortUnique(t.disappeared);
        sortUnique(t.appeared);
        if (!out.emplace(k, std::move(t)).second) throw IoError(path + ": step " + std::to_string(k) + " listed twice");
      }
      prev_class = std::move(cls);
    }
  } catch (const nlohmann::json::exception& e) {
    throw IoError(path + ": " + e.what());
  }
  return out;
}

std::vector<ReportedChange> loadReportedChanges(const stdfs::path& step_json) {
  const std::string path = step_json.string();
  const nlohmann::json j = parseFile(step_json);
  std::vector<ReportedChange> out;
  if (!j.is_object() || !j.contains("changes") || !j["changes"].is_array()) throw IoError(path + ": no \"changes\" array");
  for (const auto& c : j["changes"]) {
    if (!c.is_object() || !c.contains("uid") || !c["uid"].is_number_integer() || !c.contains("change") || !c["change"].is_string())
      throw IoError(path + ": a change without an integer \"uid\" and a \"change\" string");
    const std::string kind = c["change"].get<std::string>();
    const std::int32_t uid = c["uid"].get<std::int32_t>();
    if (kind == "moved") out.push_back({uid, ReportedKind::kMoved});
    else if (kind == "disappeared") out.push_back({uid, ReportedKind::kDisappeared});
    else if (kind == "appeared") out.push_back({uid, ReportedKind::kAppeared});
    else if (kind != "unchanged") throw IoError(path + ": unknown change '" + kind + "' of uid " + std::to_string(uid));
  }
  return out;
}

std::optional<stdfs::path> stepRecordPath(const stdfs::path& predictions, const std::string& scene, int k) {
  const std::string name = scene + "_" + std::to_string(k) + ".json";
  for (const stdfs::path& p : {predictions / scene / "steps" / name, predictions / "steps" / name}) {
    std::error_code ec;
    if (stdfs::is_regular_file(p, ec)) return p;
  }
  return std::nullopt;
}

}  // namespace rescan::eval
