#include "engine/core/nearest_field.h"

#include <cmath>
#include <string>

#include "engine/core/error.h"

namespace rescan {

void NearestField::validate() const {
  if (!(voxel > 0.0f) || !std::isfinite(voxel))
    throw InvalidArgument("NearestField::validate: voxel must be positive, got " + std::to_string(voxel));
  if (!origin.allFinite()) throw InvalidArgument("NearestField::validate: non-finite origin");
  if (dims[0] < 0 || dims[1] < 0 || dims[2] < 0)
    throw InvalidArgument("NearestField::validate: negative block dims");
  const std::size_t cells = static_cast<std::size_t>(dims[0]) * dims[1] * dims[2];
  if (block_table.size() != cells)
    throw InvalidArgument("NearestField::validate: block_table has " + std::to_string(block_table.size()) +
                          " entries, dims give " + std::to_string(cells));
  if (leaf_voxels.size() % kNearestFieldLeafVoxels != 0)
    throw InvalidArgument("NearestField::validate: leaf_voxels size is not a multiple of " +
                          std::to_string(kNearestFieldLeafVoxels));
  if (normals.size() != points.size())
    throw InvalidArgument("NearestField::validate: " + std::to_string(normals.size()) + " normals for " +
                          std::to_string(points.size()) + " points");
  const auto leaves = static_cast<std::int64_t>(leafCount());
  for (const std::int32_t b : block_table)
    if (b < -1 || b >= leaves) throw InvalidArgument("NearestField::validate: block entry " + std::to_string(b) + " out of range");
  const auto n = static_cast<std::int64_t>(points.size());
  for (const std::int32_t v : leaf_voxels)
    if (v < -1 || v >= n) throw InvalidArgument("NearestField::validate: voxel entry " + std::to_string(v) + " out of range");
}

}  // namespace rescan
