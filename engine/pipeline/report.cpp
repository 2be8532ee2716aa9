// report.md / report.json of a batch (see report.h).
#include "engine/pipeline/report.h"
#include "engine/pipeline/report_internal.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <cstdio>
#include <map>
#include <sstream>

#include "engine/eval/baseline.h"
#include "engine/eval/evaluate.h"
#include "render/plot.h"
#include "render/png.h"

namespace rescan::pipeline {

using nlohmann::json;

namespace detail {

std::string f3(double v) {
  if (std::isnan(v)) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.3f", v);
  return b;
}

json num(double v) { return std::isnan(v) ? json(nullptr) : json(v); }

const eval::VariantResult* variant(const eval::ScopeResult& s, const std::string& name) {
  for (const auto& v : s.variants)
    if (v.variant == name) return &v;
  return nullptr;
}

const eval::ScopeResult* sceneScope(const std::optional<eval::EvalReport>& r, const std::string& scene) {
  if (!r) return nullptr;
  for (const auto& s : r->scenes)
    if (s.scene == scene) return &s;
  return nullptr;
}

json scopeJson(const eval::ScopeResult& s) {
  json j;
  j["scans"] = s.scans;
  j["points"] = s.points;
  for (const auto& v : s.variants)
    j[v.variant] = {{"semantic_label", num(v.semantic_label.mean_iou)},
                    {"ap50", num(v.semantic_instance.ap50)},
                    {"ap25", num(v.semantic_instance.ap25)},
                    {"ap", num(v.semantic_instance.ap)}};
  j["instance_transfer"] = num(s.instance_transfer.mean);
  j["moved_instance_transfer"] = num(s.instance_transfer.moved_mean);
  j["moved_instances"] = s.instance_transfer.moved_instances;
  json bins = json::array();
  for (const auto& b : s.instance_transfer.moved_by_size)
    bins.push_back({{"min_points", b.min_points}, {"moved_mean", num(b.moved_mean)}, {"moved_instances", b.moved_instances}});
  j["moved_by_size"] = bins;
  j["unlabelled_rate"] = num(s.instance_transfer.unlabelled_rate);
  j["wrong_instance_rate"] = num(s.instance_transfer.wrong_instance_rate);
  const auto& cr = s.change_report;
  if (cr.scans > 0) {
    auto pr = [](const eval::ChangeScore& c) {
      return json{{"precision", num(c.precision)}, {"recall", num(c.recall)}, {"reported", c.counts.reported},
                  {"correct", c.counts.correct}, {"truth", c.counts.truth}};
    };
    j["change_report"] = {{"moved", pr(cr.moved)}, {"disappeared", pr(cr.disappeared)}, {"appeared", pr(cr.appeared)}, {"all", pr(cr.all)}};
  }
  return j;
}

std::string failureCells(const eval::ScopeResult* s) {
  if (!s) return "| - | - | - | - | - | - | - | - |";
  const auto& it = s->instance_transfer;
  auto bin = [&](std::size_t b) { return b < it.moved_by_size.size() ? f3(it.moved_by_size[b].moved_mean) : std::string("-"); };
  const auto& cr = s->change_report;
  auto pr = [&](const eval::ChangeScore& c) { return cr.scans ? f3(c.precision) + " / " + f3(c.recall) : std::string("-"); };
  return "| " + bin(0) + " | " + bin(1) + " | " + bin(2) + " | " + f3(it.unlabelled_rate) + " | " + f3(it.wrong_instance_rate) + " | " +
         pr(cr.moved) + " | " + pr(cr.disappeared) + " | " + pr(cr.appeared) + " |";
}

std::string metricCells(const eval::ScopeResult* s) {
  if (!s) return "| - | - | - | - | - | - |";
  std::string out;
  for (const char* name : {"nyu40", "scannet"}) {
    const auto* v = variant(*s, name);
    out += "| " + (v ? f3(v->semantic_label.mean_iou) : "-") + " | " + (v ? f3(v->semantic_instance.ap50) : "-") + " ";
  }
  out += "| " + f3(s->instance_transfer.mean) + " | " + f3(s->instance_transfer.moved_mean) + " |";
  return out;
}

}  // namespace detail

using namespace detail;

std::vector<PaperNumbers> paperNumbers() {
  return {{"Rescan (paper, its own dataset)", 0.859, 0.837, 0.650},
          {"fine-tuned MASC (paper)", 0.737, 0.562, 0.345}};
}

BatchScores scoreBatch(const std::filesystem::path& dataset, const std::filesystem::path& out, const BatchResult& batch,
                       const std::filesystem::path& baseline_dir, int last_step, const io::ScanFrame& frame,
                       BaselinePredictions baseline_predictions) {
  BatchScores scores;
  std::vector<std::string> ok;
  bool any_steps = false;
  for (const auto& s : batch.scenes)
    if (s.ok) {
      ok.push_back(s.scene);
      any_steps |= !s.result.steps.empty();
    }
  if (!any_steps) return scores;
  eval::DatasetEvalParams ep;
  ep.scenes = ok;
  ep.last_step = last_step;
  scores.ours = eval::evaluateDataset(dataset, out, ep);
  if (!baseline_dir.empty()) {
    if (baseline_predictions == BaselinePredictions::kCompute) {
      eval::BaselineRunParams bp;
      bp.scenes = ok;
      bp.frame = frame;
      eval::runStaticBaseline(dataset, baseline_dir, bp);
    }
    scores.baseline = eval::evaluateDataset(dataset, baseline_dir, ep);
  }
  return scores;
}

std::vector<StageTime> meanStageTimes(const BatchResult& batch) {
  std::vector<StageTime> order;
  std::map<std::string, std::pair<double, std::size_t>> sums;
  for (const auto& s : batch.scenes) {
    if (!s.ok) continue;
    for (const auto& st : s.result.steps)
      for (const auto& t : st.times) {
        auto& e = sums[t.stage];
        if (e.second == 0 && std::none_of(order.begin(), order.end(), [&](const StageTime& o) { return o.stage == t.stage; }))
          order.push_back({t.stage, 0.0});
        e.first += t.seconds;
        ++e.second;
      }
  }
  for (auto& o : order) o.seconds = sums[o.stage].first / static_cast<double>(std::max<std::size_t>(1, sums[o.stage].second));
  return order;
}

namespace {

const std::vector<eval::ChangeCheck>* changeChecks(const std::optional<eval::EvalReport>& r, const std::string& scene, int k) {
  if (!r) return nullptr;
  for (const auto& s : r->steps)
    if (s.metrics.scene == scene && s.metrics.k == k && !s.change_checks.empty()) return &s.change_checks;
  return nullptr;
}

// "(1.23, -0.45, 90°)" or "-".
std::string placeText(const std::optional<FloorPlace>& p) {
  if (!p) return "-";
  char b[96];
  std::snprintf(b, sizeof b, "(%.2f, %.2f, %ld\u00b0)", p->x, p->z, std::lround(p->yaw_deg));
  return b;
}

std::string motionText(double distance, double yaw_deg) {
  char b[64];
  std::snprintf(b, sizeof b, "%.2f m | %ld\u00b0", distance, std::lround(yaw_deg));
  return b;
}

// One step's change list in markdown: the engine's changes, and with the truth the truth's beside them.
void changeListMarkdown(std::ostringstream& os, const StepRecord& st, const std::vector<eval::ChangeCheck>* checks,
                        const ClassTable& classes) {
  if (checks) {
    os << "| uid | class | engine | from (x, z, yaw) | to (x, z, yaw) | distance | angle | truth | from | to | distance | "
          "angle | verdict |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
    for (const auto& c : *checks) {
      os << "| " << (c.uid >= 0 ? std::to_string(c.uid) : "-") << " | " << classes.name(c.class_id) << " | ";
      if (c.engine) {
        const bool moved = c.engine->kind == eval::ReportedKind::kMoved || c.engine->kind == eval::ReportedKind::kUnchanged;
        os << eval::reportedKindName(c.engine->kind) << " | " << placeText(c.engine->from) << " | " << placeText(c.engine->to)
           << " | " << (moved ? motionText(c.engine->distance, c.engine->yaw_deg) : "- | -") << " | ";
      } else {
        os << "not found | - | - | - | - | ";
      }
      if (c.truth) {
        const bool moved = c.truth->kind == eval::ReportedKind::kMoved || c.truth->kind == eval::ReportedKind::kUnchanged;
        os << eval::reportedKindName(c.truth->kind) << " | " << placeText(c.truth->from) << " | " << placeText(c.truth->to) << " | "
           << (moved && c.truth->from && c.truth->to ? motionText(c.truth->distance, c.truth->yaw_deg) : "- | -") << " | ";
      } else {
        os << (c.instance >= 0 ? "unchanged" : "no GT object") << " | - | - | - | - | ";
      }
      const bool ok = c.verdict == eval::ChangeCheck::Verdict::kOk;
      os << (ok ? "" : "**") << eval::verdictName(c.verdict) << (ok ? "" : "**") << " |\n";
    }
    return;
  }
  os << "| uid | class | change | from (x, z, yaw) | to (x, z, yaw) | distance | angle |\n| --- | --- | --- | --- | --- | --- | --- |\n";
  for (const auto& c : st.changes) {
    if (c.kind == ChangeKind::kUnchanged) continue;
    os << "| " << c.uid << " | " << classes.name(c.class_id) << " | " << changeKindName(c.kind) << " | " << placeText(c.from) << " | "
       << placeText(c.to) << " | " << (c.kind == ChangeKind::kMoved ? motionText(c.distance, c.yaw_deg) : "- | -") << " |\n";
  }
}

}  // namespace

namespace {

// A step's changes in report.json: the engine's, unchanged ones left out.
json stepChangesJson(const StepRecord& st, const ClassTable& classes) {
  json list = json::array();
  for (const auto& c : st.changes) {
    if (c.kind == ChangeKind::kUnchanged) continue;
    json e{{"uid", c.uid}, {"class", c.class_id}, {"class_name", classes.name(c.class_id)},
           {"change", std::string(changeKindName(c.kind))}, {"distance", c.distance}, {"yaw_deg", c.yaw_deg}};
    if (c.from) e["from"] = eval::floorPlaceJson(*c.from);
    if (c.to) e["to"] = eval::floorPlaceJson(*c.to);
    list.push_back(std::move(e));
  }
  return list;
}

}  // namespace

std::string reportJson(const ReportInput& in) {
  json j;
  j["format"] = "rescan-report";
  j["version"] = 1;
  j["dataset"] = in.dataset;
  j["command"] = in.command;
  j["machine"] = in.machine;
  const BatchResult& b = *in.batch;
  j["seconds"] = b.seconds;
  j["peak_rss_bytes"] = b.peak_rss_bytes;
  j["failed"] = b.failed;
  if (in.merged_shards > 0) j["merged_shards"] = in.merged_shards;
  if (in.shard)
    j["shard"] = {{"index", in.shard->index + 1}, {"count", in.shard->count}, {"dataset_root", in.shard->dataset_root},
                  {"options", in.shard->options}, {"scenes", in.shard->scenes}, {"scored", in.shard->scored},
                  {"baseline", in.shard->baseline}};
  if (in.ours) j["overall"] = scopeJson(in.ours->overall);
  if (in.baseline) j["baseline_overall"] = scopeJson(in.baseline->overall);
  if (in.ours) {
    json by_step = json::array();
    for (const auto& s : in.ours->by_step) {
      json e{{"k", s.k}, {"metrics", scopeJson(s)}};
      if (in.baseline)
        for (const auto& bs : in.baseline->by_step)
          if (bs.k == s.k) e["baseline"] = scopeJson(bs);
      by_step.push_back(e);
    }
    j["by_step"] = by_step;
  }
  json paper = json::array();
  for (const auto& p : paperNumbers())
    paper.push_back({{"method", p.method}, {"semantic_label", p.semantic_label}, {"ap50", p.ap50},
                     {"instance_transfer", p.instance_transfer}});
  j["paper"] = paper;
  json stages = json::array();
  for (const auto& t : meanStageTimes(b)) stages.push_back({{"stage", t.stage}, {"mean_seconds", t.seconds}});
  j["stage_times"] = stages;
  json scenes = json::array();
  for (std::size_t i = 0; i < b.scenes.size(); ++i) {
    const auto& s = b.scenes[i];
    json e{{"scene", s.scene}, {"ok", s.ok}, {"device", s.device}};
    if (!s.ok) e["error"] = s.error;
    if (s.ok) {
      json steps = json::array();
      for (const auto& st : s.result.steps) {
        json times = json::object();
        for (const auto& t : st.times) times[t.stage] = t.seconds;
        std::size_t moved = 0, appeared = 0, disappeared = 0;
        for (const auto& c : st.changes) {
          moved += c.kind == ChangeKind::kMoved;
          appeared += c.kind == ChangeKind::kAppeared;
          disappeared += c.kind == ChangeKind::kDisappeared;
        }
        json e_step{{"k", st.k}, {"seconds", st.seconds}, {"stages", times}, {"moved", moved},
                    {"appeared", appeared}, {"disappeared", disappeared}, {"changes", stepChangesJson(st, in.classes)}};
        if (const auto* checks = changeChecks(in.ours, s.scene, st.k)) {
          json list = json::array();
          for (const auto& c : *checks) {
            json cj = eval::changeCheckJson(c);
            cj["class_name"] = in.classes.name(c.class_id);
            list.push_back(std::move(cj));
          }
          e_step["change_checks"] = std::move(list);
        }
        steps.push_back(std::move(e_step));
      }
      e["steps"] = steps;
      e["resumed_steps"] = s.result.resumed;
    }
    if (const auto* sc = sceneScope(in.ours, s.scene)) e["metrics"] = scopeJson(*sc);
    if (const auto* sc = sceneScope(in.baseline, s.scene)) e["baseline"] = scopeJson(*sc);
    if (i < in.pictures.size()) e["pictures"] = in.pictures[i];
    scenes.push_back(e);
  }
  j["scenes"] = scenes;
  return j.dump(2) + "\n";
}

std::string reportMarkdown(const ReportInput& in) {
  const BatchResult& b = *in.batch;
  std::ostringstream os;
  char buf[512];
  os << "# Rescan batch report\n\n";
  os << "- dataset: `" << in.dataset << "`\n- command: `" << in.command << "`\n";
  if (!in.machine.empty()) os << "- machine: " << in.machine << "\n";
  if (in.shard)
    os << "- shard " << in.shard->index + 1 << " of " << in.shard->count << " (" << in.shard->scenes.size()
       << " scenes in the batch); `rescan report` merges the shards into report.md once all are done\n";
  if (in.merged_shards > 0) os << "- merged from " << in.merged_shards << " shards (seconds: their sum; memory: their peak)\n";
  std::snprintf(buf, sizeof buf, "- %zu scenes, %zu failed, %.1f s, peak memory %.0f MiB\n\n", b.scenes.size(), b.failed,
                b.seconds, static_cast<double>(b.peak_rss_bytes) / (1024.0 * 1024.0));
  os << buf;

  os << "## Overall (steps k >= 1; higher is better)\n\n";
  os << "| method | SL nyu40 | AP50 nyu40 | SL scannet | AP50 scannet | Instance Transfer | moved-object IT |\n";
  os << "| --- | --- | --- | --- | --- | --- | --- |\n";
  if (in.ours) os << "| **Rescan engine** " << metricCells(&in.ours->overall) << "\n";
  if (in.baseline) os << "| no-motion baseline " << metricCells(&in.baseline->overall) << "\n";
  for (const auto& p : paperNumbers()) {
    std::snprintf(buf, sizeof buf, "| %s | %.3f | %.3f | | | %.3f | |\n", p.method, p.semantic_label, p.ap50,
                  p.instance_transfer);
    os << buf;
  }
  os << "\nSL = Semantic Label (mean class IoU), AP50 = Semantic Instance AP at IoU 0.5, IT = Instance Transfer; "
        "the paper's rows are on its own dataset, for reference only.\n\n";

  // Where it fails: small moved objects, points left unlabelled or given to another instance, and the
  // change report against the truth (docs/eval_format.md).
  const char* fail_head =
      "| moved IT < 300 pts | 300-3000 | > 3000 | unlabelled rate | wrong-instance rate | moved P / R | disappeared P / R | "
      "appeared P / R |\n";
  os << "## Where it fails (overall; rates: lower is better)\n\n| method " << fail_head
     << "| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  if (in.ours) os << "| **Rescan engine** " << failureCells(&in.ours->overall) << "\n";
  if (in.baseline) os << "| no-motion baseline " << failureCells(&in.baseline->overall) << "\n";
  os << "\nP / R = precision / recall of the change report (the step records) against truth.json, each step against the one "
        "before; the baseline writes no change report.\n\n";

  if (in.ours && !in.ours->by_step.empty()) {
    os << "## By step (all scenes pooled per step k)\n\n";
    if (!in.by_step_plot.empty()) os << "![metrics by step](" << in.by_step_plot << ")\n\n";
    os << "| k | method | scans | SL nyu40 | AP50 nyu40 | SL scannet | AP50 scannet | IT | moved IT " << fail_head;
    os << "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
    for (const auto& s : in.ours->by_step) {
      os << "| " << s.k << " | engine | " << s.scans << " " << metricCells(&s) << " " << failureCells(&s).substr(2) << "\n";
      if (in.baseline)
        for (const auto& bs : in.baseline->by_step)
          if (bs.k == s.k)
            os << "| " << bs.k << " | baseline | " << bs.scans << " " << metricCells(&bs) << " " << failureCells(&bs).substr(2) << "\n";
    }
    os << "\n";
  }

  os << "## Per scene\n\n";
  os << "| scene | steps | SL nyu40 | AP50 nyu40 | SL scannet | AP50 scannet | IT | moved IT | baseline IT | "
        "baseline moved IT | pictures |\n";
  os << "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (std::size_t i = 0; i < b.scenes.size(); ++i) {
    const auto& s = b.scenes[i];
    if (!s.ok) {
      os << "| " << s.scene << " | **failed**: " << s.error << " | | | | | | | | | |\n";
      continue;
    }
    const auto* base = sceneScope(in.baseline, s.scene);
    os << "| " << s.scene << " | " << s.result.steps.size() << " " << metricCells(sceneScope(in.ours, s.scene)) << " "
       << (base ? f3(base->instance_transfer.mean) : "-") << " | " << (base ? f3(base->instance_transfer.moved_mean) : "-")
       << " | ";
    if (i < in.pictures.size())
      for (const auto& p : in.pictures[i]) os << "[" << std::filesystem::path(p).filename().string() << "](" << p << ") ";
    os << "|\n";
  }

  os << "\n## Changes\n\nPer step, every object the engine found moved, appeared or disappeared since the step before: "
        "from and to are the object's place on the floor (x, z in metres; yaw in degrees, relative to the object's "
        "orientation in the scan that first showed it), distance and angle the move between them (docs/run_format.md). "
        "With truth.json the truth's change of the matched object is beside it (its yaw is the whole pose's), and "
        "**missed**, **false** and **wrong kind** mark the disagreements (docs/eval_format.md).\n";
  for (const auto& s : b.scenes) {
    if (!s.ok) continue;
    for (const auto& st : s.result.steps) {
      const auto* checks = changeChecks(in.ours, s.scene, st.k);
      const bool any = checks || std::any_of(st.changes.begin(), st.changes.end(),
                                             [](const ObjectChange& c) { return c.kind != ChangeKind::kUnchanged; });
      os << "\n### " << s.scene << " step " << st.k << "\n\n";
      if (!any) {
        os << "Nothing moved, appeared or disappeared.\n";
        continue;
      }
      changeListMarkdown(os, st, checks, in.classes);
    }
  }

  os << "\n## Time\n\n";
  if (!in.stage_plot.empty()) os << "![seconds per stage by step](" << in.stage_plot << ")\n\n";
  os << "| stage | mean seconds per step |\n| --- | --- |\n";
  double total = 0.0;
  for (const auto& t : meanStageTimes(b)) {
    std::snprintf(buf, sizeof buf, "| %s | %.2f |\n", t.stage.c_str(), t.seconds);
    os << buf;
    total += t.seconds;
  }
  std::snprintf(buf, sizeof buf, "| **step** | **%.2f** |\n", total);
  os << buf;
  return os.str();
}

bool writeByStepPlot(const ReportInput& in, const std::filesystem::path& png) {
  if (!in.ours || in.ours->by_step.empty()) return false;
  std::vector<double> x;
  for (const auto& s : in.ours->by_step) x.push_back(s.k);
  using Get = double (*)(const eval::ScopeResult&);
  struct Metric {
    const char* title;
    Get get;
  };
  static const Metric kMetrics[] = {
      {"Semantic Label (nyu40)", [](const eval::ScopeResult& s) { const auto* v = variant(s, "nyu40"); return v ? v->semantic_label.mean_iou : eval::kUndefined; }},
      {"Semantic Instance AP50 (nyu40)", [](const eval::ScopeResult& s) { const auto* v = variant(s, "nyu40"); return v ? v->semantic_instance.ap50 : eval::kUndefined; }},
      {"Instance Transfer", [](const eval::ScopeResult& s) { return s.instance_transfer.mean; }},
      {"Moved-object IT", [](const eval::ScopeResult& s) { return s.instance_transfer.moved_mean; }},
      {"Moved IT, under 300 points", [](const eval::ScopeResult& s) {
         return s.instance_transfer.moved_by_size.empty() ? eval::kUndefined : s.instance_transfer.moved_by_size[0].moved_mean; }},
      {"Unlabelled rate (lower: better)", [](const eval::ScopeResult& s) { return s.instance_transfer.unlabelled_rate; }},
      {"Wrong-instance rate (lower: better)", [](const eval::ScopeResult& s) { return s.instance_transfer.wrong_instance_rate; }},
      {"Change report precision", [](const eval::ScopeResult& s) { return s.change_report.scans ? s.change_report.all.precision : eval::kUndefined; }},
      {"Change report recall", [](const eval::ScopeResult& s) { return s.change_report.scans ? s.change_report.all.recall : eval::kUndefined; }},
  };
  std::vector<render::PlotPanel> panels;
  for (const Metric& m : kMetrics) {
    render::PlotPanel panel;
    panel.title = m.title;
    panel.x = x;
    render::PlotSeries ours{"engine", {200, 50, 40}, {}}, base{"no-motion baseline", {60, 90, 170}, {}};
    for (const auto& s : in.ours->by_step) {
      ours.values.push_back(m.get(s));
      double b = eval::kUndefined;
      if (in.baseline)
        for (const auto& bs : in.baseline->by_step)
          if (bs.k == s.k) b = m.get(bs);
      base.values.push_back(b);
    }
    panel.series.push_back(std::move(ours));
    if (in.baseline) panel.series.push_back(std::move(base));
    panels.push_back(std::move(panel));
  }
  render::PlotParams pp;
  pp.title = "Metrics by step k (all scenes pooled), " + in.dataset;
  pp.columns = 3;
  render::writePng(render::plotPanels(panels, pp), png);
  return true;
}

bool writeStageTimesPlot(const ReportInput& in, const std::filesystem::path& png) {
  if (!in.batch) return false;
  const std::vector<StageTime> stages = meanStageTimes(*in.batch);
  std::vector<int> ks;
  for (const auto& s : in.batch->scenes)
    if (s.ok)
      for (const auto& st : s.result.steps)
        if (!st.times.empty() && std::find(ks.begin(), ks.end(), st.k) == ks.end()) ks.push_back(st.k);
  if (stages.empty() || ks.empty()) return false;
  std::sort(ks.begin(), ks.end());
  std::vector<double> x(ks.begin(), ks.end());
  // Seconds of `stage` (empty: the whole step) in one step record; NaN when the step has no such stage.
  auto secondsOf = [](const StepRecord& st, const std::string* stage) {
    double sum = 0.0;
    bool found = stage == nullptr;
    for (const auto& t : st.times)
      if (!stage || t.stage == *stage) {
        sum += t.seconds;
        found = true;
      }
    return found ? sum : eval::kUndefined;
  };
  std::vector<render::PlotPanel> panels;
  auto addPanel = [&](const std::string& title, const std::string* stage) {
    render::PlotPanel panel;
    panel.title = title;
    panel.x = x;
    render::PlotSeries mean{"mean over scenes", {200, 50, 40}, {}}, slowest{"slowest scene", {60, 90, 170}, {}};
    double top = 0.0;
    for (int k : ks) {
      double sum = 0.0, worst = eval::kUndefined;
      std::size_t n = 0;
      for (const auto& s : in.batch->scenes) {
        if (!s.ok) continue;
        for (const auto& st : s.result.steps) {
          if (st.k != k || st.times.empty()) continue;
          const double v = secondsOf(st, stage);
          if (std::isnan(v)) continue;
          sum += v;
          ++n;
          if (std::isnan(worst) || v > worst) worst = v;
        }
      }
      mean.values.push_back(n ? sum / static_cast<double>(n) : eval::kUndefined);
      slowest.values.push_back(worst);
      if (!std::isnan(worst)) top = std::max(top, worst);
    }
    panel.y_max = top > 0.0 ? 1.1 * top : 1.0;
    panel.series.push_back(std::move(mean));
    panel.series.push_back(std::move(slowest));
    panels.push_back(std::move(panel));
  };
  addPanel("whole step (s)", nullptr);
  for (const auto& t : stages) addPanel(t.stage + " (s)", &t.stage);
  render::PlotParams pp;
  pp.title = "Seconds per stage by step k, " + in.dataset;
  pp.columns = 4;
  render::writePng(render::plotPanels(panels, pp), png);
  return true;
}

}  // namespace rescan::pipeline
