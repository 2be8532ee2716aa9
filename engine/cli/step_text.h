#pragma once
// One-line and table renderings of a step's change report, shared by `rescan step`, `run`, `track` and `batch`.
#include <string>

#include "engine/core/class_table.h"
#include "engine/pipeline/scene_run.h"

namespace rescan::cli {

// "3 moved, 1 appeared, 0 disappeared, 9 unchanged; 4.2 s (propose 2.1, static 0.3, ...)", with
// ", 2 seen where the previous scan did not look" after "unchanged" when there are such new objects.
std::string stepSummary(const pipeline::StepRecord& record);
// One line per moved / appeared / disappeared object, with its places where the record has them:
// "  moved        chair 12    0.84 m   90.0 deg  from (1.20, -0.35) to (0.62, 0.11)".
std::string changeTable(const pipeline::StepRecord& record, const ClassTable& classes);

}  // namespace rescan::cli
