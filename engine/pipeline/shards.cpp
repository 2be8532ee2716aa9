// Shard report names, shard outputs and the merge of shard reports (see shards.h).
#include "engine/pipeline/shards.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <map>
#include <sstream>
#include <utility>

#include "engine/core/error.h"
#include "engine/core/fs.h"
#include "engine/core/text.h"

namespace rescan::pipeline {

namespace stdfs = std::filesystem;
using nlohmann::json;

std::string shardSuffix(int index, int count) {
  return ".shard-" + std::to_string(index + 1) + "-of-" + std::to_string(count);
}

std::vector<stdfs::path> shardOutputs(const std::vector<const store::Scene*>& scenes, const stdfs::path& out,
                                      const stdfs::path& baseline_dir, int index, int count) {
  std::vector<stdfs::path> owned;
  for (const store::Scene* s : scenes) {
    owned.push_back(out / s->name);
    if (!baseline_dir.empty())
      for (const auto& step : s->steps) owned.push_back(baseline_dir / (s->name + "_" + std::to_string(step.k) + ".ply"));
  }
  const std::string suffix = shardSuffix(index, count);
  for (const std::string& name : {"report" + suffix + ".md", "report" + suffix + ".json", "report_by_step" + suffix + ".png"})
    owned.push_back(out / name);
  return owned;
}

ReportShard reportShard(const store::Dataset& dataset, const BatchParams& params, bool scored, bool baseline) {
  ReportShard r;
  r.index = params.shard_index;
  r.count = params.shard_count;
  std::error_code ec;
  const stdfs::path root = stdfs::absolute(dataset.root);
  const stdfs::path canonical = stdfs::weakly_canonical(root, ec);
  r.dataset_root = (ec ? root.lexically_normal() : canonical).string();
  r.options = params.scene.options;
  BatchParams all = params;  // the whole batch: shard 1 of 1
  all.shard_index = 0;
  all.shard_count = 1;
  for (const store::Scene* s : batchScenes(dataset, all)) r.scenes.push_back(s->name);
  r.scored = scored;
  r.baseline = baseline;
  return r;
}

namespace {

std::string shown(const stdfs::path& p) { return text::printable(p.string()); }

// One shard's report as read back.
struct ShardFile {
  stdfs::path path;
  int index = 0;  // 0-based, from the file name
  json j;
};

// report.shard-<i>-of-<n>.json files in `folder`, by n, then i.
std::map<int, std::map<int, stdfs::path>> shardReportFiles(const stdfs::path& folder) {
  std::map<int, std::map<int, stdfs::path>> found;
  std::error_code ec;
  for (stdfs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    int i = 0, n = 0, used = 0;
    if (std::sscanf(name.c_str(), "report.shard-%d-of-%d.json%n", &i, &n, &used) == 2 &&
        used == static_cast<int>(name.size()) && n >= 1 && i >= 1 && i <= n && name == "report" + shardSuffix(i - 1, n) + ".json")
      found[n][i - 1] = it->path();
  }
  if (ec) fs::throwFileError(folder, "cannot list the folder", ec.value());
  return found;
}

std::string listNames(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + text::quoted(n);
  return s.empty() ? "none" : s;
}

// The first words (space-separated, as SceneRunParams::options) in which `a` and `b` differ ("" past the end).
std::pair<std::string, std::string> firstDifference(const std::string& a, const std::string& b) {
  std::istringstream sa(a), sb(b);
  for (;;) {
    std::string wa, wb;
    const bool ha = static_cast<bool>(sa >> wa), hb = static_cast<bool>(sb >> wb);
    if (wa != wb || (!ha && !hb)) return {wa, wb};
  }
}

ReportShard shardOf(const ShardFile& f) {
  const json& s = f.j.at("shard");
  ReportShard r;
  r.index = s.at("index").get<int>() - 1;
  r.count = s.at("count").get<int>();
  r.dataset_root = s.at("dataset_root").get<std::string>();
  r.options = s.at("options").get<std::string>();
  r.scenes = s.at("scenes").get<std::vector<std::string>>();
  r.scored = s.at("scored").get<bool>();
  r.baseline = s.at("baseline").get<bool>();
  return r;
}

// The outcome of one scene as its shard reported it; a finished scene's steps from its step records.
SceneOutcome sceneOf(const json& e, const stdfs::path& folder) {
  SceneOutcome o;
  o.scene = e.at("scene").get<std::string>();
  o.ok = e.at("ok").get<bool>();
  o.device = e.value("device", std::string());
  if (!o.ok) {
    o.error = e.value("error", std::string());
    return o;
  }
  o.result.scene = o.scene;
  o.result.dir = folder / o.scene;
  o.result.predictions = o.result.dir / "predictions";
  o.result.resumed = e.value("resumed_steps", std::size_t{0});
  for (const json& st : e.at("steps")) {
    const stdfs::path record = sceneRecordPath(folder, o.scene, st.at("k").get<int>());
    o.result.steps.push_back(parseStepRecord(fs::readFile(record), record.string()));
    o.result.seconds += o.result.steps.back().seconds;
  }
  return o;
}

}  // namespace

ShardSet readShardSet(const stdfs::path& folder) {
  const auto found = shardReportFiles(folder);
  const std::string where = shown(folder) + ": ";
  if (found.empty())
    throw InvalidArgument(where + "no shard reports (report.shard-<i>-of-<n>.json) in it; `rescan report` merges the "
                                  "reports of `rescan batch --shard i/n` runs into this folder");
  if (found.size() > 1) {
    std::string splits;
    for (const auto& [n, files] : found)
      splits += std::string(splits.empty() ? "" : "; ") + "of " + std::to_string(n) + ": " + files.begin()->second.filename().string() +
                (files.size() > 1 ? " and " + std::to_string(files.size() - 1) + " more" : "");
    throw InvalidArgument(where + "shard reports of different splits (" + splits +
                          "); one batch's shards all have the same n: remove the reports of the other split");
  }
  const int n = found.begin()->first;
  const auto& files = found.begin()->second;
  std::vector<std::string> missing, missing_files;
  for (int i = 0; i < n; ++i)
    if (!files.count(i)) {
      missing.push_back(std::to_string(i + 1));
      missing_files.push_back("report" + shardSuffix(i, n) + ".json");
    }
  if (!missing.empty()) {
    std::string shards, names;
    for (std::size_t m = 0; m < missing.size(); ++m) {
      shards += (m ? ", " : "") + missing[m];
      names += (m ? ", " : "") + missing_files[m];
    }
    throw InvalidArgument(where + (missing.size() == 1 ? "shard " : "shards ") + shards + " of " + std::to_string(n) +
                          (missing.size() == 1 ? " is" : " are") + " missing (no " + names + "): run `rescan batch ... --shard " +
                          missing[0] + "/" + std::to_string(n) + "` into this folder first");
  }

  std::vector<ShardFile> shards;
  std::vector<ReportShard> infos;
  for (const auto& [i, path] : files) {
    ShardFile f{path, i, {}};
    try {
      f.j = json::parse(fs::readFile(path, 1ull << 30));
      if (f.j.value("format", std::string()) != "rescan-report" || !f.j.contains("shard"))
        throw IoError(shown(path) + ": not a shard report of `rescan batch --shard` (format rescan-report with \"shard\")");
      infos.push_back(shardOf(f));
      if (infos.back().index != i || infos.back().count != n)
        throw IoError(shown(path) + ": it says it is shard " + std::to_string(infos.back().index + 1) + " of " +
                      std::to_string(infos.back().count) + ", its name shard " + std::to_string(i + 1) + " of " + std::to_string(n));
    } catch (const json::exception& e) {
      throw IoError(shown(path) + ": malformed shard report (" + e.what() + ")");
    }
    shards.push_back(std::move(f));
  }

  // One batch: the same dataset, options, scenes and scoring in every shard.
  const ReportShard& first = infos[0];
  for (std::size_t s = 1; s < infos.size(); ++s) {
    const ReportShard& o = infos[s];
    auto differ = [&](const std::string& what, const std::string& a, const std::string& b) {
      throw InvalidArgument(where + shards[s].path.filename().string() + " is not of the same batch as " +
                            shards[0].path.filename().string() + ": its " + what + " " + a + ", not " + b);
    };
    if (o.dataset_root != first.dataset_root) differ("dataset is", text::quoted(o.dataset_root), text::quoted(first.dataset_root));
    if (o.options != first.options) {
      const auto [a, b] = firstDifference(o.options, first.options);
      differ("pipeline options have", text::quoted(a), text::quoted(b));
    }
    if (o.scenes != first.scenes) differ("scene list is", listNames(o.scenes), listNames(first.scenes));
    if (o.scored != first.scored || o.baseline != first.baseline)
      differ("scoring is", std::string(o.scored ? "evaluated" : "--no-eval") + (o.baseline ? "" : " --no-baseline"),
             std::string(first.scored ? "evaluated" : "--no-eval") + (first.baseline ? "" : " --no-baseline"));
  }

  ShardSet set;
  set.folder = folder;
  set.count = n;
  set.batch = first;
  set.batch.index = 0;
  set.dataset = shards[0].j.value("dataset", first.dataset_root);
  std::vector<std::vector<SceneOutcome>> outcomes(static_cast<std::size_t>(n));
  std::vector<std::vector<std::vector<std::string>>> pictures(static_cast<std::size_t>(n));
  for (std::size_t s = 0; s < shards.size(); ++s) {
    const ShardFile& f = shards[s];
    set.reports.push_back(f.path);
    try {
      set.commands.push_back(f.j.value("command", std::string()));
      set.machines.push_back(f.j.value("machine", std::string()));
      set.result.seconds += f.j.at("seconds").get<double>();
      set.result.peak_rss_bytes = std::max(set.result.peak_rss_bytes, f.j.at("peak_rss_bytes").get<std::size_t>());
      std::vector<std::string> expected, listed;
      for (std::size_t p = static_cast<std::size_t>(f.index); p < first.scenes.size(); p += static_cast<std::size_t>(n))
        expected.push_back(first.scenes[p]);
      for (const json& e : f.j.at("scenes")) {
        outcomes[s].push_back(sceneOf(e, folder));
        listed.push_back(outcomes[s].back().scene);
        pictures[s].push_back(e.value("pictures", std::vector<std::string>()));
      }
      if (listed != expected)
        throw InvalidArgument(where + f.path.filename().string() + " has the scenes " + listNames(listed) + ", but shard " +
                              std::to_string(f.index + 1) + " of " + std::to_string(n) + " of its batch has " +
                              listNames(expected));
    } catch (const json::exception& e) {
      throw IoError(shown(f.path) + ": malformed shard report (" + e.what() + ")");
    }
  }
  // Batch order: position p of the batch's scenes is scene p / n of shard p mod n (shardScenes).
  for (std::size_t p = 0; p < first.scenes.size(); ++p) {
    const std::size_t s = p % static_cast<std::size_t>(n), j = p / static_cast<std::size_t>(n);
    set.result.scenes.push_back(std::move(outcomes[s][j]));
    set.pictures.push_back(std::move(pictures[s][j]));
    set.result.failed += set.result.scenes.back().ok ? 0 : 1;
  }
  return set;
}

}  // namespace rescan::pipeline
