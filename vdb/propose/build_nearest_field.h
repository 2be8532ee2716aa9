#pragma once
// Building the scan's NearestField (engine/core/nearest_field.h) with OpenVDB: the sparse topology of the
// voxels near the surface is an OpenVDB mask grid (points voxelised, then dilated), flattened into the
// plain arrays that the scoring and ICP kernels read (Rescan section 3.3).
#include <cstdint>

#include "engine/core/nearest_field.h"
#include "engine/core/point_cloud.h"

namespace rescan::vdb {

struct NearestFieldParams {
  float voxel = 0.02f;  // metres: voxel side (the stored point is exact for the voxel centre)
  float band = 0.10f;   // metres: voxels whose centre is within this of a scan point get that point
};

struct NearestFieldStats {
  std::size_t active_voxels = 0;  // voxels holding a point index
  std::size_t leaves = 0;         // 8^3 blocks
  double seconds = 0.0;
};

// The field of `scan` (scan frame). Requires normals (InvalidArgument otherwise, and for a non-finite
// coordinate or normal, a non-positive voxel or band, or more than 2^31-1 points). An empty scan gives an
// empty field (every lookup -1). Each voxel whose centre lies within `band` of some scan point holds the
// index of the scan point nearest to its centre (ties: the lowest index), exactly. Deterministic on any
// thread count. `stats` is optional.
NearestField buildNearestField(const PointCloud& scan, const NearestFieldParams& params = {},
                               NearestFieldStats* stats = nullptr);

}  // namespace rescan::vdb
