// Shared text renderings of evaluation reports (see eval_text.h).
#include "engine/cli/eval_text.h"

#include <cmath>
#include <cstdio>
#include <sstream>

namespace rescan::cli {

std::string fmt3(double v) {
  if (std::isnan(v)) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.3f", v);
  return b;
}

namespace {
void line(std::ostringstream& os, const char* f, auto... args) {
  char b[512];
  std::snprintf(b, sizeof b, f, args...);
  os << b;
}
}  // namespace

std::string overallTable(const eval::EvalReport& r) {
  std::ostringstream os;
  const auto& ov = r.overall;
  // Overall: one column per variant.
  line(os, "%-40s", "Overall");
  for (const auto& v : ov.variants) line(os, " %9s", v.variant.c_str());
  os << "\n";
  auto row = [&](const char* name, auto get) {
    line(os, "  %-38s", name);
    for (const auto& v : ov.variants) line(os, " %9s", fmt3(get(v)).c_str());
    os << "\n";
  };
  row("Semantic Label (mean class IoU)", [](const eval::VariantResult& v) { return v.semantic_label.mean_iou; });
  row("Semantic Instance (AP, IoU 0.5)", [](const eval::VariantResult& v) { return v.semantic_instance.ap50; });
  row("Semantic Instance AP25", [](const eval::VariantResult& v) { return v.semantic_instance.ap25; });
  row("Semantic Instance AP (IoU 0.50:0.90)", [](const eval::VariantResult& v) { return v.semantic_instance.ap; });
  const auto& it = ov.instance_transfer;
  line(os, "  %-38s %9s   mean over %zu scans of the mean over GT instances\n", "Instance Transfer (mean IoU)",
       fmt3(it.mean).c_str(), it.scans);
  if (it.scans_with_truth == 0)
    line(os, "  %-38s %9s   no truth.json: changed objects unknown\n", "Moved-object Instance Transfer", "-");
  else
    line(os, "  %-38s %9s   mean over all %zu changed instances of %zu steps\n", "Moved-object Instance Transfer",
         fmt3(it.moved_mean).c_str(), it.moved_instances, it.scans_with_truth);

  return os.str();
}

}  // namespace rescan::cli
