#pragma once
// Formatting pieces shared by the batch report (report.cpp) and the ablation table (ablation.cpp); internal
// to rescan_pipeline.
#include <nlohmann/json.hpp>

#include <optional>
#include <string>

#include "engine/eval/metrics.h"

namespace rescan::pipeline::detail {

std::string f3(double v);                     // "%.3f", "-" for NaN
nlohmann::json num(double v);                 // the number, null for NaN
const eval::VariantResult* variant(const eval::ScopeResult& s, const std::string& name);
const eval::ScopeResult* sceneScope(const std::optional<eval::EvalReport>& r, const std::string& scene);
nlohmann::json scopeJson(const eval::ScopeResult& s);  // both variants' SL/AP50/AP25/AP, IT, moved IT
// Markdown cells "| SL nyu40 | AP50 nyu40 | SL scannet | AP50 scannet | IT | moved IT |" ("-" without s).
std::string metricCells(const eval::ScopeResult* s);

}  // namespace rescan::pipeline::detail
