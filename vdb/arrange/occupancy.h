#pragma once
// Voxel occupancy sets for the arrangement terms (Rescan section 3.4; docs/arrangement.md): the dynamic scan
// voxels of the coverage term and the posed objects' surface and solid occupancy of the coverage and
// intersection terms. Sorted packed voxel keys behind a pimpl, so that counts, intersections and per-voxel
// indexing are cheap, with an OpenVDB MaskGrid of the same voxels built on the first operation that needs
// one (contains, the topology operations, dilation). This header speaks only core types.
//
// Voxels: cubes of side `voxel` metres anchored at the scan-frame origin; the voxel of a point p is
// (floor(p.x / voxel), floor(p.y / voxel), floor(p.z / voxel)). Coordinates must stay within +-2^20
// voxels of the origin (52 km at 5 cm): InvalidArgument otherwise.
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "engine/core/math.h"

namespace rescan::vdb {

struct VoxelCoord {
  std::int32_t x = 0, y = 0, z = 0;
  bool operator==(const VoxelCoord&) const = default;
};

// Packed voxel key: x, y, z each offset by 2^20 and stored in 21 bits, x highest, then z, then y lowest,
// so that a sorted key array holds every (x, z) column as one contiguous run of ascending y.
std::uint64_t packVoxel(const VoxelCoord& c);
VoxelCoord unpackVoxel(std::uint64_t key);

class VoxelSet {
 public:
  VoxelSet();                     // empty, voxel 0.05 m
  explicit VoxelSet(float voxel); // empty; voxel > 0 and finite, InvalidArgument otherwise
  ~VoxelSet();
  VoxelSet(const VoxelSet& o);
  VoxelSet& operator=(const VoxelSet& o);
  VoxelSet(VoxelSet&& o) noexcept;
  VoxelSet& operator=(VoxelSet&& o) noexcept;

  // Surface occupancy: every voxel that holds at least one of `points` mapped by `pose`.
  // Throws InvalidArgument for a bad voxel size or a non-finite / out-of-range point. Empty input: empty set.
  static VoxelSet fromPoints(std::span<const Vec3f> points, float voxel, const Pose& pose = Pose::identity());
  // Solid occupancy: the surface voxels of fromPoints, then every (x, z) column filled between its lowest and
  // highest occupied voxel (column fill). A closed surface becomes its filled interior; an open, partial
  // scan of a piece of furniture (no bottom, no back) still fills everything between the top it shows and
  // the lowest point seen in that column, while the empty space under a table top stays empty, so a chair
  // tucked under a table does not count as interpenetrating it. Flood fill from outside would need a
  // watertight surface, which partial scans never give.
  static VoxelSet solidFromPoints(std::span<const Vec3f> points, float voxel, const Pose& pose = Pose::identity());
  // A set from packed keys (any order, duplicates allowed).
  static VoxelSet fromKeys(std::span<const std::uint64_t> keys, float voxel);

  float voxelSize() const;
  std::size_t count() const;      // active voxels
  bool empty() const { return count() == 0; }
  double volume() const;          // count() * voxel^3, m^3
  bool contains(const Vec3f& p) const;
  // Active voxels of both (OpenVDB topology intersection). InvalidArgument when voxel sizes differ.
  std::size_t intersectionCount(const VoxelSet& other) const;
  // Active voxels of either (OpenVDB topology union). InvalidArgument when voxel sizes differ.
  std::size_t unionCount(const VoxelSet& other) const;
  // This set without the voxels of `other` (OpenVDB topology difference). InvalidArgument when sizes differ.
  VoxelSet minus(const VoxelSet& other) const;
  // This set grown by `voxels` voxels in the 26-neighbourhood sense (a cube of side 2*voxels+1 per voxel).
  VoxelSet dilated(int voxels) const;
  // This set without every voxel that lies within `voxels` face steps of a voxel outside it (erosion in the
  // 6-neighbourhood, OpenVDB's NN_FACE, computed on the keys): a 20^3 block loses its outer layer and
  // keeps 18^3; a one-voxel-thick sheet vanishes.
  VoxelSet eroded(int voxels) const;

  std::span<const std::uint64_t> keys() const;  // sorted ascending, unique
  std::vector<Vec3f> centers() const;           // voxel centres in key order, metres
  // For every voxel of this set that is also in `base`: its rank in base.keys(), ascending.
  // InvalidArgument when voxel sizes differ.
  std::vector<std::uint32_t> indicesIn(const VoxelSet& base) const;
  // The same for the surface voxels of `points` mapped by `pose` (fromPoints(points, voxelSize(), pose)
  // .indicesIn(*this) without building that set's grid): ranks in keys(), ascending.
  std::vector<std::uint32_t> ranksOfPoints(std::span<const Vec3f> points, const Pose& pose = Pose::identity()) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Overlap counts of every pair of sets in different groups (pairs within one group are skipped: the
// candidate poses of one object never coexist) and, when `sides` is given (one entry per set), on
// different sides only (e.g. solids against eroded solids). Returns (a < b, count > 0) sorted by (a, b).
// All sets must share one voxel size (InvalidArgument otherwise); groups.size() == sets.size().
// Time: O(total voxels log) plus the number of (voxel, pair) incidences; memory linear in the voxels.
struct PairOverlap {
  std::uint32_t a = 0, b = 0;
  std::uint32_t count = 0;  // voxels in both
  bool operator==(const PairOverlap&) const = default;
};
std::vector<PairOverlap> pairwiseOverlaps(std::span<const VoxelSet> sets, std::span<const std::int32_t> groups,
                                         std::span<const std::uint8_t> sides = {});

}  // namespace rescan::vdb
