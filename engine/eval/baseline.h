#pragma once
// The no-motion baseline (docs/reference.md, "Labels of unmoved objects"): every point of the next scan takes
// the labels of its nearest point in the previous labelled scan, as if nothing had moved. The floor a real
// pipeline must beat by far, and a way to run `rescan eval` end to end without one.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "engine/core/point_cloud.h"
#include "engine/eval/evaluate.h"
#include "engine/io/ply.h"

namespace rescan::eval {

struct StaticBaselineParams {
  float max_dist = 0.05f;  // metres; farther points stay unlabelled (class 0, no instance)
};

struct PointLabels {
  std::vector<std::int32_t> class_id;     // one per point of the labelled scan
  std::vector<std::int32_t> instance_id;  // kNoInstance = none
};

// Labels for every point of `next`: class and instance of the nearest point of `prev` within max_dist
// (ties: the lowest index), else 0 / kNoInstance. Only positions of `next` are read (never its labels).
// Non-finite points of `next` stay unlabelled. Throws InvalidArgument when `prev` lacks class or instance
// labels or max_dist is not positive and finite.
PointLabels staticBaseline(const PointCloud& prev, const PointCloud& next, const StaticBaselineParams& params = {});

struct BaselineRunParams {
  StaticBaselineParams baseline;
  std::vector<std::string> scenes;  // only these scenes (empty: all)
  io::ScanFrame frame;              // the scans' up axis and unit (read into metres, written back in it)
  // Also write <out>/<scene>_0.ply as a copy of the GT of step 0 (the given input), so the folder holds
  // the complete sequence for viewers and tools; `rescan eval` never reads step 0.
  bool write_step0 = true;
  ProgressFn progress;
};

struct BaselineSummary {
  std::size_t scenes = 0;
  std::size_t files = 0;  // PLY files written, step 0 copies included
};

// For every selected scene: step 1 from the GT of step 0, each later step from the baseline's own
// prediction of the step before. Writes <out>/<scene>_<k>.ply (io::writePly, reference layout): the
// points of GT scan k in its order (positions, normals, colours, radius as in the GT file) with the
// predicted labels. GT labels of step k >= 1 are never read into the prediction.
// Throws IoError naming the file for unreadable GT or unwritable output, InvalidArgument for an unknown scene.
BaselineSummary runStaticBaseline(const std::filesystem::path& dataset_root, const std::filesystem::path& out,
                                  const BaselineRunParams& params = {});

}  // namespace rescan::eval
