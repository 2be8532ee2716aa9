#pragma once
// Export of GT and predictions in the ScanNet evaluation text layout (docs/eval_format.md, "ScanNet
// export"), so that outside scripts (ScanNet's evaluate_semantic_label.py / evaluate_semantic_instance.py,
// the Rescan authors' evaluate_instance_transfer.py) score exactly the data `rescan eval` scores.
// The layout is documented in docs/eval_format.md.
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "engine/eval/evaluate.h"

namespace rescan::eval {

struct ExportParams {
  std::vector<std::string> scenes;  // only these scenes (empty: all)
  bool use_truth = true;            // also write instance_transfer/changed/<scan>.txt from truth.json
  ProgressFn progress;
};

struct ExportSummary {
  std::size_t scans = 0;  // steps k >= 1 exported
  std::size_t masks = 0;  // predicted instance mask files written
};

// Writes every step k >= 1 of the selected scenes under `out` (created if needed; existing files of the
// same names are replaced). Reads and checks inputs exactly as evaluateDataset (same errors), and also
// throws IoError naming the PLY when an instance id is 999 or more, which the 1000*class + instance + 1
// encoding cannot hold, or a class id is negative.
ExportSummary exportEval(const std::filesystem::path& dataset_root, const std::filesystem::path& predictions,
                         const std::filesystem::path& out, const ExportParams& params = {});

}  // namespace rescan::eval
