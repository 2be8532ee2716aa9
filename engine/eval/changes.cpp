// The change report scored against the truth (changes.h).
#include "engine/eval/changes.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>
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

// A truth.json pose (16 numbers, row-major 4x4) as a floor place; nullopt when it is not 16 numbers.
std::optional<Pose> truthPose(const nlohmann::json& o) {
  if (!o.contains("pose") || !o["pose"].is_array() || o["pose"].size() != 16) return std::nullopt;
  Pose p;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) p.R(r, c) = o["pose"][static_cast<std::size_t>(4 * r + c)].get<double>();
    p.t(r) = o["pose"][static_cast<std::size_t>(4 * r + 3)].get<double>();
  }
  return p;
}

std::optional<FloorPlace> placeOf(const std::map<std::int32_t, Pose>& poses, std::int32_t id) {
  auto it = poses.find(id);
  if (it == poses.end()) return std::nullopt;
  return FloorPlace::of(it->second);
}

}  // namespace

std::string_view reportedKindName(ReportedKind kind) {
  switch (kind) {
    case ReportedKind::kMoved: return "moved";
    case ReportedKind::kDisappeared: return "disappeared";
    case ReportedKind::kAppeared: return "appeared";
    case ReportedKind::kUnchanged: return "unchanged";
    case ReportedKind::kSeen: return "seen";
  }
  return "unchanged";
}

std::string_view verdictName(ChangeCheck::Verdict v) {
  switch (v) {
    case ChangeCheck::Verdict::kOk: return "ok";
    case ChangeCheck::Verdict::kMissed: return "missed";
    case ChangeCheck::Verdict::kFalse: return "false";
    case ChangeCheck::Verdict::kWrongKind: return "wrong kind";
  }
  return "ok";
}

namespace {

nlohmann::json sideJson(ReportedKind kind, double distance, double yaw_deg, const std::optional<FloorPlace>& from,
                        const std::optional<FloorPlace>& to) {
  nlohmann::json j{{"change", std::string(reportedKindName(kind))}, {"distance", distance}, {"yaw_deg", yaw_deg}};
  if (from) j["from"] = floorPlaceJson(*from);
  if (to) j["to"] = floorPlaceJson(*to);
  return j;
}

}  // namespace

nlohmann::json floorPlaceJson(const FloorPlace& p) { return {{"x", p.x}, {"z", p.z}, {"yaw_deg", p.yaw_deg}}; }

std::optional<FloorPlace> floorPlaceIn(const nlohmann::json& entry, const char* key) {
  if (!entry.contains(key)) return std::nullopt;
  const nlohmann::json& p = entry.at(key);
  return FloorPlace{p.at("x").get<double>(), p.at("z").get<double>(), p.at("yaw_deg").get<double>()};
}

nlohmann::json changeCheckJson(const ChangeCheck& c) {
  nlohmann::json j{{"verdict", std::string(verdictName(c.verdict))}, {"uid", c.uid}, {"instance", c.instance}, {"class", c.class_id}};
  if (c.engine) j["engine"] = sideJson(c.engine->kind, c.engine->distance, c.engine->yaw_deg, c.engine->from, c.engine->to);
  if (c.truth) j["truth"] = sideJson(c.truth->kind, c.truth->distance, c.truth->yaw_deg, c.truth->from, c.truth->to);
  return j;
}

std::vector<ChangeCheck> checkChanges(std::span<const ReportedChange> reported, const std::map<std::int32_t, std::int32_t>& now,
                                      const std::map<std::int32_t, std::int32_t>* before, const TruthChanges& truth) {
  std::map<std::int32_t, const TruthChange*> by_instance;
  for (const TruthChange& t : truth.details) by_instance[t.instance] = &t;
  std::set<std::int32_t> listed;  // true changes already on a line
  std::vector<ChangeCheck> out;
  for (const ReportedChange& r : reported) {
    std::int32_t gt = kNoInstance;  // as scoreChanges: disappeared objects by the previous scan
    if (r.kind == ReportedKind::kDisappeared && before == nullptr) {
      gt = r.uid;
    } else {
      const auto& map = r.kind == ReportedKind::kDisappeared ? *before : now;
      if (auto it = map.find(r.uid); it != map.end()) gt = it->second;
    }
    const auto t = by_instance.find(gt);
    const TruthChange* truth_change = t == by_instance.end() ? nullptr : t->second;
    const bool truly_changed = truth_change && truth_change->kind != ReportedKind::kUnchanged;
    ChangeCheck c;
    c.uid = r.uid;
    c.instance = gt;
    c.class_id = truth_change ? truth_change->class_id : r.class_id;
    c.engine = r;
    if (truth_change) c.truth = *truth_change;
    if (r.kind == ReportedKind::kUnchanged || r.kind == ReportedKind::kSeen) {  // no claim: missed if it changed
      if (!truly_changed || !listed.insert(gt).second) continue;
      c.verdict = ChangeCheck::Verdict::kMissed;
    } else if (truly_changed && truth_change->kind == r.kind && listed.insert(gt).second) {
      c.verdict = ChangeCheck::Verdict::kOk;
    } else if (truly_changed && truth_change->kind != r.kind) {
      listed.insert(gt);
      c.verdict = ChangeCheck::Verdict::kWrongKind;
    } else {
      c.verdict = ChangeCheck::Verdict::kFalse;
    }
    out.push_back(std::move(c));
  }
  for (const TruthChange& t : truth.details) {
    if (t.kind == ReportedKind::kUnchanged || listed.count(t.instance)) continue;
    ChangeCheck c;
    c.verdict = ChangeCheck::Verdict::kMissed;
    c.instance = t.instance;
    c.class_id = t.class_id;
    c.truth = t;
    out.push_back(std::move(c));
  }
  return out;
}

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
    std::map<std::int32_t, Pose> prev_pose;           // instance -> pose in step k-1
    for (const auto& step : j["steps"]) {
      if (!step.contains("k") || !step["k"].is_number_integer()) throw IoError(path + ": a step without an integer \"k\"");
      const int k = step["k"].get<int>();
      std::map<std::int32_t, std::int32_t> cls;
      std::map<std::int32_t, Pose> pose;
      for (const auto& o : step.value("objects", nlohmann::json::array())) {
        const std::int32_t id = o.at("instance").get<std::int32_t>();
        cls[id] = o.at("class").get<std::int32_t>();
        if (const auto p = truthPose(o)) pose[id] = *p;
      }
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
          TruthChange d{.instance = id, .class_id = it->second, .kind = ReportedKind::kUnchanged};
          if (type != "new") d.from = placeOf(prev_pose, id);
          if (type != "removed") d.to = placeOf(pose, id);
          if (type == "moved" || type == "swapped" || type == "carried") {
            d.distance = c.value("distance", 0.0);
            if (auto a = prev_pose.find(id), b = pose.find(id); a != prev_pose.end() && b != pose.end())
              d.yaw_deg = yawDelta(a->second, b->second) * 180.0 / std::numbers::pi;
            if (params.moved.moved(d.distance, c.value("yaw_deg", 0.0) * std::numbers::pi / 180.0)) {
              t.moved.push_back(id);
              d.kind = ReportedKind::kMoved;
            }
          } else if (type == "removed") {
            t.disappeared.push_back(id);
            d.kind = ReportedKind::kDisappeared;
          } else if (type == "new") {
            t.appeared.push_back(id);
            d.kind = ReportedKind::kAppeared;
          } else {
            throw IoError(path + ": step " + std::to_string(k) + ": unknown change type '" + type + "'");
          }
          t.details.push_back(d);
        }
        std::sort(t.details.begin(), t.details.end(), [](const TruthChange& a, const TruthChange& b) { return a.instance < b.instance; });
        sortUnique(t.moved);
        sortUnique(t.disappeared);
        sortUnique(t.appeared);
        if (!out.emplace(k, std::move(t)).second) throw IoError(path + ": step " + std::to_string(k) + " listed twice");
      }
      prev_class = std::move(cls);
      prev_pose = std::move(pose);
    }
  } catch (const nlohmann::json::exception& e) {
    throw IoError(path + ": " + e.what());
  }
  return out;
}

std::vector<ReportedChange> loadReportedChanges(const stdfs::path& step_json, bool keep_unchanged) {
  const std::string path = step_json.string();
  const nlohmann::json j = parseFile(step_json);
  std::vector<ReportedChange> out;
  if (!j.is_object() || !j.contains("changes") || !j["changes"].is_array()) throw IoError(path + ": no \"changes\" array");
  for (const auto& c : j["changes"]) {
    if (!c.is_object() || !c.contains("uid") || !c["uid"].is_number_integer() || !c.contains("change") || !c["change"].is_string())
      throw IoError(path + ": a change without an integer \"uid\" and a \"change\" string");
    const std::string kind = c["change"].get<std::string>();
    ReportedChange r{.uid = c["uid"].get<std::int32_t>()};
    if (kind == "moved") r.kind = ReportedKind::kMoved;
    else if (kind == "disappeared") r.kind = ReportedKind::kDisappeared;
    else if (kind == "appeared") r.kind = ReportedKind::kAppeared;
    else if (kind == "unchanged") r.kind = ReportedKind::kUnchanged;
    else if (kind == "seen") r.kind = ReportedKind::kSeen;
    else throw IoError(path + ": unknown change '" + kind + "' of uid " + std::to_string(r.uid));
    if ((r.kind == ReportedKind::kUnchanged || r.kind == ReportedKind::kSeen) && !keep_unchanged) continue;
    try {  // the rest is optional (records before these fields lack from / to)
      r.class_id = c.value("class", 0);
      r.distance = c.value("distance", 0.0);
      r.yaw_deg = c.value("yaw_deg", 0.0);
      r.from = floorPlaceIn(c, "from");
      r.to = floorPlaceIn(c, "to");
    } catch (const nlohmann::json::exception& e) {
      throw IoError(path + ": change of uid " + std::to_string(r.uid) + ": " + e.what());
    }
    out.push_back(std::move(r));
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
