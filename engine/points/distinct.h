#pragma once
// Coincident points collapsed before any graph or neighbourhood is built (docs/stages.md, "Input
// preparation"). Real scans hold duplicate points (overlapping frames written twice, zero-depth pixels);
// k-nearest-neighbour graphs over thousands of coincident points degenerate (every point's neighbours are
// the same few, the graph cut's work grows with the square of the pile). The pipeline runs on one
// representative per cell of `tolerance` metres (the first point of the cell in input order, all its
// attributes) and the per-point labels are copied back to every input point afterwards.
#include <cstdint>
#include <vector>

#include "engine/core/point_cloud.h"

namespace rescan::points {

struct DistinctParams {
  float tolerance = 1e-4f;  // metres: points in the same cell of this size are one point (0.1 mm)
};

struct DistinctPoints {
  PointCloud cloud;                  // the representatives, in input order; the input itself when nothing collapsed
  std::vector<std::uint32_t> of;     // input point -> its representative's index in `cloud` (empty: identity)
  std::size_t collapsed = 0;         // input points merged into an earlier one
};

// Throws InvalidArgument for a non-positive or non-finite tolerance. Deterministic (no thread dependence).
DistinctPoints collapseDuplicates(const PointCloud& cloud, const DistinctParams& params = {});

// `original` with the class_id / instance_id of `labelled` (labels per representative, as from a pipeline
// run on DistinctPoints::cloud) copied to every point through `of` (empty: `labelled` is per input point).
// Throws InvalidArgument for mismatched sizes.
PointCloud expandLabels(const PointCloud& original, const PointCloud& labelled, const std::vector<std::uint32_t>& of);

}  // namespace rescan::points
