#pragma once
// NearestField: for every voxel near a scan's surface, the index of the scan point nearest to the voxel
// centre (Rescan section 3.3: the lookup that makes pose scoring and ICP constant time per point).
// A plain-value, flattened sparse grid that a compute shader reads as four arrays:
//   block_table   dims[0]*dims[1]*dims[2] int32, block (bx, by, bz) at (bx*dims[1] + by)*dims[2] + bz:
//                 -1 (no voxel of this L^3 block is near the surface) or a leaf number
//   leaf_voxels   L^3 int32 per leaf, voxel (i, j, k) of the block at (i*L + j)*L + k: -1 or a point index
//   points        scan positions (x, y, z, 0), metres, scan frame
//   normals       scan normals (x, y, z, 0), unit length
// Voxel (cx, cy, cz) covers origin + voxel * [c, c + 1). Built by vdb::buildNearestField (OpenVDB);
// consumed by kernels/ (score_poses, icp_step) on the CPU and on Vulkan. The stored point is the nearest
// to the voxel centre (within half a voxel diagonal of the nearest to any point inside the voxel): callers
// compute the exact distance to it and reject it beyond their own maximum distance.
// L = kNearestFieldLeafDim (8, an OpenVDB leaf), defined with the shaders in shaders/shared/nearest_field_grid.h
// (plain numbers, no Vulkan), so the C++ and GLSL lookups cannot disagree on the block layout.
#include <array>
#include <cstdint>
#include <vector>

#include "engine/core/math.h"
#include "shaders/shared/nearest_field_grid.h"

namespace rescan {

inline constexpr int kNearestFieldLeafLog2 = NEAREST_FIELD_LEAF_LOG2;      // log2 of the block side
inline constexpr int kNearestFieldLeafDim = NEAREST_FIELD_LEAF_DIM;        // voxels per block side (8)
inline constexpr int kNearestFieldLeafVoxels = NEAREST_FIELD_LEAF_VOXELS;  // voxels per block (512)

struct NearestField {
  float voxel = 0.02f;                          // voxel side, metres
  float band = 0.10f;                           // every point within `band` of a voxel centre was considered
  Vec3f origin = Vec3f::Zero();                 // corner of block (0, 0, 0), scan frame, metres
  std::array<std::int32_t, 3> dims{0, 0, 0};    // blocks per axis
  std::vector<std::int32_t> block_table;        // see the file comment
  std::vector<std::int32_t> leaf_voxels;        // kNearestFieldLeafVoxels per leaf
  std::vector<std::array<float, 4>> points;     // xyz0
  std::vector<std::array<float, 4>> normals;    // xyz0

  std::size_t leafCount() const { return leaf_voxels.size() / kNearestFieldLeafVoxels; }
  bool empty() const { return points.empty(); }
  // Index of the stored scan point for the voxel containing p, or -1 (outside the band or the table).
  // The arithmetic is the shaders' (float, floor of (p - origin) / voxel), so CPU and GPU agree. Free of
  // branches on p (out-of-range lookups read entry 0 and discard it), so that a kernel's loop of lookups
  // keeps many loads in flight instead of stalling on each mispredicted miss.
  std::int32_t lookup(const Vec3f& p) const {
    if (block_table.empty()) return -1;
    const float inv = 1.0f / voxel;
    const float g[3] = {(p.x() - origin.x()) * inv, (p.y() - origin.y()) * inv, (p.z() - origin.z()) * inv};
    bool in = true;
    std::int32_t c[3];
    for (int a = 0; a < 3; ++a) {
      // Also rejects NaN: the comparisons are false. The value converted is in range either way.
      const bool ok = (g[a] >= 0.0f) & (g[a] < static_cast<float>(dims[a] * kNearestFieldLeafDim));
      in = in & ok;
      c[a] = static_cast<std::int32_t>(ok ? g[a] : 0.0f);
    }
    constexpr int s = kNearestFieldLeafLog2, m = kNearestFieldLeafDim - 1, L = kNearestFieldLeafDim;
    const std::size_t block = (static_cast<std::size_t>(c[0] >> s) * dims[1] + (c[1] >> s)) * dims[2] + (c[2] >> s);
    const std::int32_t leaf = block_table[in ? block : 0];
    const bool hit = in & (leaf >= 0);
    const std::size_t slot = static_cast<std::size_t>(hit ? leaf : 0) * kNearestFieldLeafVoxels + ((c[0] & m) * L + (c[1] & m)) * L + (c[2] & m);
    const std::int32_t v = leaf_voxels[slot];
    return hit ? v : -1;
  }
  // Throws InvalidArgument naming the problem when the arrays are inconsistent (sizes, indices out of
  // range, non-positive voxel).
  void validate() const;
};

}  // namespace rescan
