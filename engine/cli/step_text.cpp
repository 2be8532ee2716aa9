// Change-report renderings (see step_text.h).
#include "engine/cli/step_text.h"

#include <cmath>
#include <cstdio>

namespace rescan::cli {

std::string stepSummary(const pipeline::StepRecord& r) {
  std::size_t counts[5] = {0, 0, 0, 0, 0};  // by ChangeKind
  for (const auto& c : r.changes) ++counts[static_cast<int>(c.kind)];
  char b[256];
  std::snprintf(b, sizeof b, "%zu moved, %zu appeared, %zu disappeared, %zu unchanged", counts[1], counts[2], counts[3], counts[0]);
  std::string s = b;
  if (counts[4]) s += ", " + std::to_string(counts[4]) + " seen where the previous scan did not look";
  std::snprintf(b, sizeof b, "; %.1f s (", r.seconds);
  s += b;
  for (std::size_t i = 0; i < r.times.size(); ++i) {
    std::snprintf(b, sizeof b, "%s%s %.1f", i ? ", " : "", r.times[i].stage.c_str(), r.times[i].seconds);
    s += b;
  }
  s += ")";
  if (r.registration.applied) {  // the scan was moved into the model's frame first
    const Vec3d& t = r.registration.translation;
    std::snprintf(b, sizeof b, "; registered: turned %.1f deg, shifted %.2f m", r.registration.yaw_deg, std::hypot(t.x(), t.z()));
    s += b;
  }
  return s;
}

std::string changeTable(const pipeline::StepRecord& r, const ClassTable& classes) {
  std::string s;
  char b[256];
  for (const auto& c : r.changes) {
    if (c.kind == pipeline::ChangeKind::kUnchanged) continue;
    const std::string what = classes.name(c.class_id) + " " + std::to_string(c.uid);
    if (c.kind == pipeline::ChangeKind::kMoved)
      std::snprintf(b, sizeof b, "    %-12s %-22s %6.2f m %7.1f deg", "moved", what.c_str(), c.distance, c.yaw_deg);
    else
      std::snprintf(b, sizeof b, "    %-12s %-22s", std::string(pipeline::changeKindName(c.kind)).c_str(), what.c_str());
    s += b;
    // Where from and where to (x, z in metres; absent in records before these fields).
    if (c.from) {
      std::snprintf(b, sizeof b, "  from (%.2f, %.2f)", c.from->x, c.from->z);
      s += b;
    }
    if (c.to) {
      std::snprintf(b, sizeof b, "  %s (%.2f, %.2f)", c.from ? "to" : "at", c.to->x, c.to->z);
      s += b;
    }
    s += "\n";
  }
  return s;
}

}  // namespace rescan::cli
