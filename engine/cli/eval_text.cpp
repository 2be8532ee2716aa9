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
  if (it.scans_with_truth > 0 && it.moved_by_size.size() == 3) {
    static const char* kBins[3] = {"  moved, under 300 points", "  moved, 300-3000 points", "  moved, over 3000 points"};
    for (int b = 0; b < 3; ++b)
      line(os, "  %-38s %9s   %zu instances\n", kBins[b], fmt3(it.moved_by_size[static_cast<std::size_t>(b)].moved_mean).c_str(),
           it.moved_by_size[static_cast<std::size_t>(b)].moved_instances);
  }
  line(os, "  %-38s %9s   of %llu GT points with an instance (lower is better)\n", "Unlabelled rate", fmt3(it.unlabelled_rate).c_str(),
       static_cast<unsigned long long>(it.labelled_points));
  line(os, "  %-38s %9s   given another instance's id (lower is better)\n", "Wrong-instance rate", fmt3(it.wrong_instance_rate).c_str());
  const auto& cr = ov.change_report;
  if (cr.scans == 0) {
    line(os, "  %-38s %9s   no step records with truth.json\n", "Change report (precision / recall)", "-");
  } else {
    auto kind = [&](const char* name, const eval::ChangeScore& c) {
      line(os, "  %-38s %9s   recall %s (%llu of %llu reported correct, %llu true)\n", name, fmt3(c.precision).c_str(),
           fmt3(c.recall).c_str(), static_cast<unsigned long long>(c.counts.correct), static_cast<unsigned long long>(c.counts.reported),
           static_cast<unsigned long long>(c.counts.truth));
    };
    kind("Change report precision, all", cr.all);
    kind("  moved", cr.moved);
    kind("  disappeared", cr.disappeared);
    kind("  appeared", cr.appeared);
  }

  return os.str();
}

std::string byStepTable(const eval::EvalReport& r) {
  std::ostringstream os;
  if (r.by_step.empty()) return "";
  const std::string v = r.overall.variants.empty() ? "" : r.overall.variants.front().variant;
  line(os, "%-12s %5s %8s %8s %7s %7s %7s %7s %7s %7s %11s %11s %11s\n", "By step k", "scans", ("SL-" + v).c_str(),
       ("AP50-" + v).c_str(), "IT", "moved", "<300", "unlab.", "wrong", "chg P", "moved P/R", "disap. P/R", "appear. P/R");
  auto pr = [](const eval::ChangeScore& c) { return fmt3(c.precision) + "/" + fmt3(c.recall); };
  for (const auto& s : r.by_step) {
    const auto* var = s.variants.empty() ? nullptr : &s.variants.front();
    const auto& it = s.instance_transfer;
    const auto& cr = s.change_report;
    line(os, "  %-10d %5zu %8s %8s %7s %7s %7s %7s %7s %7s %11s %11s %11s\n", s.k, s.scans,
         var ? fmt3(var->semantic_label.mean_iou).c_str() : "-", var ? fmt3(var->semantic_instance.ap50).c_str() : "-",
         fmt3(it.mean).c_str(), fmt3(it.moved_mean).c_str(),
         it.moved_by_size.empty() ? "-" : fmt3(it.moved_by_size[0].moved_mean).c_str(), fmt3(it.unlabelled_rate).c_str(),
         fmt3(it.wrong_instance_rate).c_str(), cr.scans ? fmt3(cr.all.precision).c_str() : "-",
         cr.scans ? pr(cr.moved).c_str() : "-", cr.scans ? pr(cr.disappeared).c_str() : "-", cr.scans ? pr(cr.appeared).c_str() : "-");
  }
  return os.str();
}

}  // namespace rescan::cli
