// The paper's Table 2 on a dataset (see ablation.h).
#include "engine/pipeline/ablation.h"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <sstream>

#include "engine/core/error.h"
#include "engine/pipeline/report.h"
#include "engine/pipeline/report_internal.h"

namespace rescan::pipeline {

using nlohmann::json;
using namespace detail;

std::vector<AblationRow> paperAblationRows() {
  auto terms = [](bool coverage, bool geometry, bool intersection, bool hysteresis) {
    arrange::TermSwitches t;
    t.coverage = coverage;
    t.geometry = geometry;
    t.intersection = intersection;
    t.hysteresis = hysteresis;
    return t;
  };
  return {{"no-coverage", "no coverage term", terms(false, true, true, true)},
          {"no-geometry", "no geometry term", terms(true, false, true, true)},
          {"no-intersection", "no intersection term", terms(true, true, false, true)},
          {"no-hysteresis", "no hysteresis term", terms(true, true, true, false)},
          {"full", "full method", terms(true, true, true, true)},
          {"arrangement", "full method's arrangement alone (no passes)", terms(true, true, true, true), false}};
}

std::vector<AblationRow> ablationRowsByName(const std::vector<std::string>& names) {
  const auto all = paperAblationRows();
  std::vector<AblationRow> rows;
  for (const auto& n : names) {
    bool found = false;
    for (const auto& r : all)
      if (r.name == n) {
        rows.push_back(r);
        found = true;
      }
    if (!found)
      throw InvalidArgument("unknown ablation row '" + n +
                            "' (rows: no-coverage, no-geometry, no-intersection, no-hysteresis, full, arrangement)");
  }
  return rows;
}

std::vector<PaperAblationNumbers> paperAblationNumbers() {
  return {{"no-coverage", 0.061, 0.058, 0.048},
          {"no-geometry", 0.853, 0.825, 0.617},
          {"no-intersection", 0.859, 0.781, 0.584},
          {"no-hysteresis", 0.870, 0.818, 0.226},
          {"full", 0.859, 0.837, 0.650}};
}

AblationResult runAblation(const store::Dataset& dataset, const std::filesystem::path& out, const AblationParams& params) {
  if (params.rows.empty()) throw InvalidArgument("ablation: no rows to run");
  for (std::size_t i = 0; i < params.rows.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (params.rows[i].name == params.rows[j].name)
        throw InvalidArgument("ablation: row '" + params.rows[i].name + "' given twice");
  const auto t0 = std::chrono::steady_clock::now();
  AblationResult result;
  for (const auto& row : params.rows) {
    BatchParams bp = params.batch;
    bp.scene.step.arrange.enabled = row.enabled;
    if (!row.passes) {
      bp.scene.step.stay.enabled = false;
      bp.scene.step.rescue.enabled = false;
      bp.scene.step.lookalike.enabled = false;
      bp.scene.step.carry.enabled = false;
    }
    bp.scene.pictures = false;
    if (!bp.scene.options.empty()) bp.scene.options.push_back(' ');
    bp.scene.options.append("ablation-row=").append(row.name);
    if (params.progress)
      bp.progress = [&](const BatchProgress& p) { params.progress(row.name, p); };
    AblationRowResult rr;
    rr.row = row;
    rr.batch = runBatch(dataset, out / row.name, bp);
    // The baseline is scored once, on the scenes the first row finished.
    const bool with_baseline = params.baseline && !result.baseline;
    BatchScores s = scoreBatch(dataset.root, out / row.name, rr.batch,
                               with_baseline ? out / "baseline" : std::filesystem::path(), bp.scene.until_step,
                               bp.scene.frame);
    rr.report = std::move(s.ours);
    if (s.baseline) result.baseline = std::move(s.baseline);
    result.rows.push_back(std::move(rr));
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

namespace {

double meanStep(const BatchResult& b) {
  double total = 0.0;
  for (const auto& t : meanStageTimes(b)) total += t.seconds;
  return total;
}

// SL nyu40, AP50 nyu40, IT, moved IT of a scope.
struct Cells {
  double sl = eval::kUndefined, ap50 = eval::kUndefined, it = eval::kUndefined, moved = eval::kUndefined;
};
Cells cells(const std::optional<eval::EvalReport>& r) {
  Cells c;
  if (!r) return c;
  if (const auto* v = variant(r->overall, "nyu40")) {
    c.sl = v->semantic_label.mean_iou;
    c.ap50 = v->semantic_instance.ap50;
  }
  c.it = r->overall.instance_transfer.mean;
  c.moved = r->overall.instance_transfer.moved_mean;
  return c;
}

}  // namespace

std::string ablationMarkdown(const AblationResult& result, const std::string& command, const std::string& machine) {
  std::ostringstream os;
  char buf[512];
  os << "# Rescan ablation (the paper's Table 2)\n\n- command: `" << command << "`\n";
  if (!machine.empty()) os << "- machine: " << machine << "\n";
  std::snprintf(buf, sizeof buf, "- %.1f s in all\n\n", result.seconds);
  os << buf;
  os << "| row | SL | AP50 | Instance Transfer | moved-object IT | mean step s | failed scenes |\n";
  os << "| --- | --- | --- | --- | --- | --- | --- |\n";
  for (const auto& r : result.rows) {
    const Cells c = cells(r.report);
    std::snprintf(buf, sizeof buf, "| %s | %s | %s | %s | %s | %.2f | %zu |\n", r.row.label.c_str(), f3(c.sl).c_str(),
                  f3(c.ap50).c_str(), f3(c.it).c_str(), f3(c.moved).c_str(), meanStep(r.batch), r.batch.failed);
    os << buf;
  }
  if (result.baseline) {
    const Cells c = cells(result.baseline);
    std::snprintf(buf, sizeof buf, "| no-motion baseline | %s | %s | %s | %s | | |\n", f3(c.sl).c_str(),
                  f3(c.ap50).c_str(), f3(c.it).c_str(), f3(c.moved).c_str());
    os << buf;
  }
  os << "\nNYU40 variant (the paper's). Each term row is the whole pipeline without that arrangement term; the "
        "last row is the full method's arrangement without the passes after it (re-identification, lookalikes, "
        "carried objects). The paper's Table 2, on its own dataset, for reference:\n\n";
  os << "| row | SL | AP50 | Instance Transfer |\n| --- | --- | --- | --- |\n";
  for (const auto& p : paperAblationNumbers()) {
    std::snprintf(buf, sizeof buf, "| %s | %.3f | %.3f | %.3f |\n", p.row, p.semantic_label, p.ap50, p.instance_transfer);
    os << buf;
  }
  return os.str();
}

std::string ablationJson(const AblationResult& result, const std::string& command, const std::string& machine) {
  json j;
  j["format"] = "rescan-ablation";
  j["version"] = 1;
  j["command"] = command;
  j["machine"] = machine;
  j["seconds"] = result.seconds;
  json rows = json::array();
  for (const auto& r : result.rows) {
    json e{{"row", r.row.name},
           {"label", r.row.label},
           {"terms",
            {{"coverage", r.row.enabled.coverage},
             {"geometry", r.row.enabled.geometry},
             {"intersection", r.row.enabled.intersection},
             {"hysteresis", r.row.enabled.hysteresis}}},
           {"passes", r.row.passes},
           {"failed_scenes", r.batch.failed},
           {"mean_step_seconds", meanStep(r.batch)}};
    if (r.report) e["overall"] = scopeJson(r.report->overall);
    rows.push_back(e);
  }
  j["rows"] = rows;
  if (result.baseline) j["baseline_overall"] = scopeJson(result.baseline->overall);
  json paper = json::array();
  for (const auto& p : paperAblationNumbers())
    paper.push_back({{"row", p.row}, {"semantic_label", p.semantic_label}, {"ap50", p.ap50},
                     {"instance_transfer", p.instance_transfer}});
  j["paper"] = paper;
  return j.dump(2) + "\n";
}

}  // namespace rescan::pipeline
