#pragma once
// Text renderings of evaluation reports shared by `rescan eval`, `rescan run` and later reports.
#include <string>

#include "engine/eval/metrics.h"

namespace rescan::cli {

// "%.3f", or "-" for an undefined (NaN) value.
std::string fmt3(double v);

// The overall block of `rescan eval`: one column per variant (SL, AP50, AP25, AP), then Instance Transfer,
// moved-object Instance Transfer (and by object size), the unlabelled and wrong-instance rates and the
// change report's precision and recall.
std::string overallTable(const eval::EvalReport& report);
// Every metric by step index k (pooled over scenes): the first variant's SL and AP50, IT, moved IT, moved
// IT of objects under 300 points, unlabelled and wrong-instance rates, change-report precision / recall.
std::string byStepTable(const eval::EvalReport& report);

}  // namespace rescan::cli
