#pragma once
// Text renderings of evaluation reports shared by `rescan eval`, `rescan run` and later reports.
#include <string>

#include "engine/eval/metrics.h"

namespace rescan::cli {

// "%.3f", or "-" for an undefined (NaN) value.
std::string fmt3(double v);

// The overall block of `rescan eval`: one column per variant (SL, AP50, AP25, AP), then Instance Transfer
// and moved-object Instance Transfer.
std::string overallTable(const eval::EvalReport& report);

}  // namespace rescan::cli
