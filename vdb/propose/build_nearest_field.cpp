// NearestField construction (Rescan section 3.3: constant-time nearest scan point for pose scoring).
// 1. The leaves (8^3 voxel blocks, OpenVDB's leaf layout and coordinates) that meet the cube of
//    ceil(band / voxel + 0.5) voxels around some scan point's voxel: every voxel whose centre is within
//    `band` of a point lies in one of them.
// 2. Flatten the leaves (8^3 blocks) into a dense block table over their bounding box.
// 3. Each leaf gathers the points of its 3x3x3 neighbour leaves and keeps, per voxel, the point nearest to
//    the voxel centre within `band` (exact; each leaf is written by one task, so the result does not
//    depend on thread count or scheduling). The work is the scan's points times the voxels of one band
//    sphere (about 500 at the defaults), where the vector propagation this replaced did 27 distance tests
//    per active voxel per sweep, six sweeps, and was exact only up to near-ties.
#include "vdb/propose/build_nearest_field.h"

#include <openvdb/Types.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "engine/core/error.h"

namespace rescan::vdb {
namespace {

constexpr int kDim = kNearestFieldLeafDim;
constexpr int kVox = kNearestFieldLeafVoxels;

void checkInput(const PointCloud& scan, const NearestFieldParams& params) {
  if (!(params.voxel > 0.0f) || !std::isfinite(params.voxel))
    throw InvalidArgument("buildNearestField: voxel must be positive, got " + std::to_string(params.voxel));
  if (!(params.band > 0.0f) || !std::isfinite(params.band))
    throw InvalidArgument("buildNearestField: band must be positive, got " + std::to_string(params.band));
  // Each leaf gathers the points of its 3x3x3 neighbour leaves only (phase 3), so the band may reach at
  // most one leaf: ceil(band / voxel + 0.5) <= 8 voxels.
  if (std::ceil(static_cast<double>(params.band) / params.voxel + 0.5) > kDim)
    throw InvalidArgument("buildNearestField: band " + std::to_string(params.band) + " m is more than 7.5 voxels of " +
                          std::to_string(params.voxel) + " m");
  scan.validate("buildNearestField: scan");
  if (!scan.empty() && !scan.hasNormals()) throw InvalidArgument("buildNearestField: the scan needs normals");
  if (scan.size() > static_cast<std::size_t>(std::numeric_limits<std::int32_t>::max()))
    throw InvalidArgument("buildNearestField: too many points (" + std::to_string(scan.size()) + ")");
  for (std::size_t i = 0; i < scan.size(); ++i)
    if (!scan.positions[i].allFinite() || !scan.normals[i].allFinite())
      throw InvalidArgument("buildNearestField: non-finite coordinate or normal at point " + std::to_string(i));
}

// The scan as the field's xyz0 arrays.
void copyPoints(const PointCloud& scan, NearestField& f) {
  f.points.resize(scan.size());
  f.normals.resize(scan.size());
  for (std::size_t i = 0; i < scan.size(); ++i) {
    const Vec3f& p = scan.positions[i];
    const Vec3f& n = scan.normals[i];
    f.points[i] = {p.x(), p.y(), p.z(), 0.f};
    f.normals[i] = {n.x(), n.y(), n.z(), 0.f};
  }
}

// OpenVDB index space: voxel c covers [c, c+1) * voxel in world coordinates.
struct VoxelCoords {
  double inv = 1.0;  // 1 / voxel
  openvdb::Coord operator()(const Vec3f& p) const {
    return openvdb::Coord(static_cast<openvdb::Int32>(std::floor(p.x() * inv)),
                          static_cast<openvdb::Int32>(std::floor(p.y() * inv)),
                          static_cast<openvdb::Int32>(std::floor(p.z() * inv)));
  }
};

// Phase 1: the leaves of the field, those that meet the cube of `radius` voxels around some point's voxel
// (the leaves of the point voxels dilated by `radius` over 26-neighbours; radius <= kDim, so a cube reaches
// at most one leaf beyond the point's own along each axis). Each point marks the neighbours of its own
// leaf that its cube meets, as bits of a 3x3x3 mask; the masks are merged per leaf and expanded. Sorted
// by leaf origin (x, then y, then z). A set computed on leaves, not voxels: dilating the voxel topology
// (OpenVDB morphology) to the same end cost a third of the field, most of it on one thread.
std::vector<openvdb::Coord> bandLeaves(const PointCloud& scan, const VoxelCoords& coordOf, int radius) {
  for (const Vec3f& p : scan.positions)
    if (std::abs(p.x() * coordOf.inv) > 1e8 || std::abs(p.y() * coordOf.inv) > 1e8 || std::abs(p.z() * coordOf.inv) > 1e8)
      throw InvalidArgument("buildNearestField: coordinates too large for the voxel size");
  constexpr int s = kNearestFieldLeafLog2;
  struct Marked {
    std::array<int, 3> leaf;  // the point's own leaf (leaf coordinates: voxel >> 3)
    std::uint32_t mask;       // bit (dx+1)*9 + (dy+1)*3 + dz+1: the cube meets the neighbour (dx, dy, dz)
    bool operator<(const Marked& o) const { return leaf != o.leaf ? leaf < o.leaf : mask < o.mask; }
  };
  std::vector<Marked> marks(scan.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, scan.size(), 4096), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      const openvdb::Coord c = coordOf(scan.positions[i]);
      std::array<int, 3> lo{}, hi{};
      Marked m;
      for (int a = 0; a < 3; ++a) {
        m.leaf[static_cast<std::size_t>(a)] = c[a] >> s;  // floor division (arithmetic shift)
        lo[static_cast<std::size_t>(a)] = ((c[a] - radius) >> s) - (c[a] >> s);  // -1 or 0
        hi[static_cast<std::size_t>(a)] = ((c[a] + radius) >> s) - (c[a] >> s);  // 0 or 1
      }
      m.mask = 0;
      for (int dx = lo[0]; dx <= hi[0]; ++dx)
        for (int dy = lo[1]; dy <= hi[1]; ++dy)
          for (int dz = lo[2]; dz <= hi[2]; ++dz) m.mask |= 1u << ((dx + 1) * 9 + (dy + 1) * 3 + dz + 1);
      marks[i] = m;
    }
  });
  tbb::parallel_sort(marks.begin(), marks.end());
  std::vector<std::array<int, 3>> leaves;
  for (std::size_t i = 0; i < marks.size();) {
    std::uint32_t mask = 0;
    std::size_t j = i;
    for (; j < marks.size() && marks[j].leaf == marks[i].leaf; ++j) mask |= marks[j].mask;
    const std::array<int, 3>& l = marks[i].leaf;
    for (int b = 0; b < 27; ++b)
      if (mask & (1u << b)) leaves.push_back({l[0] + b / 9 - 1, l[1] + (b / 3) % 3 - 1, l[2] + b % 3 - 1});
    i = j;
  }
  tbb::parallel_sort(leaves.begin(), leaves.end());
  leaves.erase(std::unique(leaves.begin(), leaves.end()), leaves.end());
  std::vector<openvdb::Coord> origins;
  origins.reserve(leaves.size());
  for (const auto& l : leaves) origins.emplace_back(l[0] * kDim, l[1] * kDim, l[2] * kDim);
  return origins;
}

// The field's leaves, numbered in bandLeaves' order.
struct Leaves {
  std::vector<openvdb::Coord> origin;  // index-space origin of each leaf (multiples of 8)
  openvdb::Coord bmin;                 // smallest leaf origin: block (0, 0, 0)
  std::size_t size() const { return origin.size(); }
  // Block coordinates of leaf l.
  std::array<int, 3> block(std::size_t l) const {
    const openvdb::Coord b = origin[l] - bmin;
    return {b.x() / kDim, b.y() / kDim, b.z() / kDim};
  }
};

std::size_t blockIndex(const NearestField& f, int bx, int by, int bz) {
  return (static_cast<std::size_t>(bx) * f.dims[1] + by) * f.dims[2] + bz;
}

// Phase 2: leaves -> block table over their bounding box; sets the field's dims, origin and block_table.
Leaves flattenLeaves(std::vector<openvdb::Coord> origins, float voxel, NearestField& f) {
  Leaves lv;
  openvdb::Coord bmin(std::numeric_limits<openvdb::Int32>::max()), bmax(std::numeric_limits<openvdb::Int32>::min());
  for (const openvdb::Coord& o : origins) {
    bmin.minComponent(o);
    bmax.maxComponent(o);
  }
  lv.origin = std::move(origins);
  lv.bmin = bmin;
  const std::size_t leaves = lv.size();
  for (int a = 0; a < 3; ++a) f.dims[static_cast<std::size_t>(a)] = (bmax[a] - bmin[a]) / kDim + 1;
  f.origin = Vec3f(static_cast<float>(bmin.x() * static_cast<double>(voxel)),
                   static_cast<float>(bmin.y() * static_cast<double>(voxel)),
                   static_cast<float>(bmin.z() * static_cast<double>(voxel)));
  const std::size_t cells = static_cast<std::size_t>(f.dims[0]) * f.dims[1] * f.dims[2];
  if (cells > (std::size_t{1} << 31)) throw InvalidArgument("buildNearestField: block table too large (scan extent)");
  f.block_table.assign(cells, -1);
  for (std::size_t l = 0; l < leaves; ++l) {
    const auto b = lv.block(l);
    f.block_table[blockIndex(f, b[0], b[1], b[2])] = static_cast<std::int32_t>(l);
  }
  return lv;
}

// Voxel centre in the same float arithmetic as lookups (origin + (c + 0.5) * voxel, local coordinates).
Vec3f centre(const NearestField& f, int cx, int cy, int cz) {
  return Vec3f(f.origin.x() + (static_cast<float>(cx) + 0.5f) * f.voxel,
               f.origin.y() + (static_cast<float>(cy) + 0.5f) * f.voxel,
               f.origin.z() + (static_cast<float>(cz) + 0.5f) * f.voxel);
}


// The scan's points grouped by the leaf their voxel lies in: leaf l holds index[start[l] .. start[l+1]),
// in point order (a counting sort, so the grouping does not depend on thread count).
struct PointsByLeaf {
  std::vector<std::size_t> start;
  std::vector<std::int32_t> index;
};

PointsByLeaf groupByLeaf(const PointCloud& scan, const NearestField& f, const Leaves& lv, const VoxelCoords& coordOf) {
  PointsByLeaf g;
  g.start.assign(lv.size() + 1, 0);
  std::vector<std::int32_t> leaf_of(scan.size());
  for (std::size_t i = 0; i < scan.size(); ++i) {
    const openvdb::Coord c = coordOf(scan.positions[i]) - lv.bmin;
    leaf_of[i] = f.block_table[blockIndex(f, c.x() / kDim, c.y() / kDim, c.z() / kDim)];
    ++g.start[static_cast<std::size_t>(leaf_of[i]) + 1];
  }
  for (std::size_t l = 0; l < lv.size(); ++l) g.start[l + 1] += g.start[l];
  g.index.resize(scan.size());
  std::vector<std::size_t> fill(g.start.begin(), g.start.end() - 1);
  for (std::size_t i = 0; i < scan.size(); ++i) g.index[fill[static_cast<std::size_t>(leaf_of[i])]++] = static_cast<std::int32_t>(i);
  return g;
}

// Neighbour leaves of each leaf (3x3x3, -1 where absent).
std::vector<std::array<std::int32_t, 27>> neighbourLeaves(const NearestField& f, const Leaves& lv) {
  std::vector<std::array<std::int32_t, 27>> nbr(lv.size());
  for (std::size_t l = 0; l < lv.size(); ++l) {
    const auto [bx, by, bz] = lv.block(l);
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const int x = bx + dx, y = by + dy, z = bz + dz;
          const bool in = x >= 0 && y >= 0 && z >= 0 && x < f.dims[0] && y < f.dims[1] && z < f.dims[2];
          nbr[l][static_cast<std::size_t>((dx + 1) * 9 + (dy + 1) * 3 + dz + 1)] = in ? f.block_table[blockIndex(f, x, y, z)] : -1;
        }
  }
  return nbr;
}

// Voxels [lo, hi] (clipped to 0..kDim-1; empty when lo > hi) of a leaf starting at voxel `first` along one
// axis whose centre lies within `reach` of coordinate v (reach is the band plus a hair, so that rounding
// never drops a voxel the exact distance test below keeps).
std::array<int, 2> voxelRange(float v, float origin, float voxel, int first, float reach) {
  const float u = (v - origin) / voxel - static_cast<float>(first) - 0.5f, r = reach / voxel;
  return {std::max(static_cast<int>(std::ceil(u - r)), 0), std::min(static_cast<int>(std::floor(u + r)), kDim - 1)};
}

// One row of a leaf (the kDim voxels along z at one x, y): each voxel whose centre (cz along z) lies within
// the band of the point (z coordinate pz, squared x-y distance dxy) takes it when it is nearer than the
// voxel's best so far (ties: the lower index). The whole row, branch-free: a fixed-length loop over
// unaliased rows, kept rolled so that GCC vectorises it instead of unrolling it (faster than the shorter
// exact z range per point, docs/propose.md); voxels beyond the band fail d <= band2, so the result is the same.
inline void updateRow(float* __restrict row_d2, std::int32_t* __restrict row_best, const float* __restrict cz, float pz,
                      float dxy, float band2, std::int32_t idx) {
#pragma GCC unroll 1
  for (int k = 0; k < kDim; ++k) {
    const float dz = pz - cz[k];
    const float d = dxy + dz * dz;
    const bool take = (d <= band2) & ((d < row_d2[k]) | ((d == row_d2[k]) & (idx < row_best[k])));
    row_best[k] = take ? idx : row_best[k];
    row_d2[k] = take ? d : row_d2[k];
  }
}

// Phase 3: the field's leaf_voxels. Each leaf gathers the points of its 3x3x3 neighbour leaves (a voxel's
// band reaches at most ceil(band / voxel + 0.5) < 8 voxels, one leaf, away) and keeps, per voxel, the
// point nearest to the centre within `band` (ties: the lower index). Exact, and independent of the order
// in which points and leaves are visited.
void nearestWithinBand(const PointCloud& scan, const Leaves& lv, const VoxelCoords& coordOf, NearestField& f) {
  const PointsByLeaf group = groupByLeaf(scan, f, lv, coordOf);
  const std::vector<std::array<std::int32_t, 27>> nbr = neighbourLeaves(f, lv);
  const float band2 = f.band * f.band, reach = f.band * 1.0001f + 1e-6f;
  f.leaf_voxels.assign(lv.size() * kVox, -1);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, lv.size(), 8), [&](const tbb::blocked_range<std::size_t>& r) {
    std::array<float, kVox> best_d2;
    for (std::size_t l = r.begin(); l != r.end(); ++l) {
      std::int32_t* best = f.leaf_voxels.data() + l * kVox;
      best_d2.fill(std::numeric_limits<float>::infinity());
      const openvdb::Coord b = lv.origin[l] - lv.bmin;
      // Voxel centres along each axis, in the lookups' float arithmetic (origin + (c + 0.5) * voxel).
      std::array<float, kDim> cx, cy, cz;
      for (int i = 0; i < kDim; ++i) {
        const Vec3f c = centre(f, b.x() + i, b.y() + i, b.z() + i);
        cx[static_cast<std::size_t>(i)] = c.x();
        cy[static_cast<std::size_t>(i)] = c.y();
        cz[static_cast<std::size_t>(i)] = c.z();
      }
      for (const std::int32_t nl : nbr[l]) {
        if (nl < 0) continue;
        for (std::size_t s = group.start[static_cast<std::size_t>(nl)]; s < group.start[static_cast<std::size_t>(nl) + 1]; ++s) {
          const std::int32_t idx = group.index[s];
          const auto& p = f.points[static_cast<std::size_t>(idx)];
          const auto ri = voxelRange(p[0], f.origin.x(), f.voxel, b.x(), reach);
          if (ri[0] > ri[1]) continue;
          const auto rj = voxelRange(p[1], f.origin.y(), f.voxel, b.y(), reach);
          if (rj[0] > rj[1]) continue;
          const auto rk = voxelRange(p[2], f.origin.z(), f.voxel, b.z(), reach);
          if (rk[0] > rk[1]) continue;
          for (int i = ri[0]; i <= ri[1]; ++i) {
            const float dx = p[0] - cx[static_cast<std::size_t>(i)];
            for (int j = rj[0]; j <= rj[1]; ++j) {
              const float dy = p[1] - cy[static_cast<std::size_t>(j)];
              const float dxy = dx * dx + dy * dy;
              if (dxy > band2) continue;
              const std::size_t row = static_cast<std::size_t>((i * kDim + j) * kDim);
              updateRow(best_d2.data() + row, best + row, cz.data(), p[2], dxy, band2, idx);
            }
          }
        }
      }
    }
  });
}

}  // namespace

NearestField buildNearestField(const PointCloud& scan, const NearestFieldParams& params, NearestFieldStats* stats) {
  const auto t0 = std::chrono::steady_clock::now();
  checkInput(scan, params);
  NearestField f;
  f.voxel = params.voxel;
  f.band = params.band;
  NearestFieldStats st;
  if (scan.empty()) {
    if (stats) *stats = st;
    return f;
  }
  copyPoints(scan, f);

  const VoxelCoords coordOf{1.0 / params.voxel};
  const int radius = static_cast<int>(std::ceil(static_cast<double>(params.band) * coordOf.inv + 0.5));
  const Leaves lv = flattenLeaves(bandLeaves(scan, coordOf, radius), params.voxel, f);
  nearestWithinBand(scan, lv, coordOf, f);

  for (const std::int32_t v : f.leaf_voxels) st.active_voxels += v >= 0 ? 1 : 0;
  st.leaves = lv.size();
  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (stats) *stats = st;
  return f;
}

}  // namespace rescan::vdb
