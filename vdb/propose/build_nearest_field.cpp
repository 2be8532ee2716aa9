// NearestField construction (Rescan section 3.3: constant-time nearest scan point for pose scoring).
// 1. OpenVDB MaskGrid: activate the voxel of every scan point, dilate by ceil(band / voxel + 0.5) voxels
//    (26-neighbour), so every voxel whose centre is within `band` of a point is active.
// 2. Flatten the leaves (8^3 blocks) into a dense block table over their bounding box.
// 3. Seed each point's own voxel with the point nearest to the voxel centre, then propagate candidates
//    between 26-neighbours (Jacobi sweeps into a second buffer, so the result does not depend on thread
//    count or scheduling), as many sweeps as the dilation radius. Finally drop entries farther than
//    `band` from their voxel centre.
#include "vdb/propose/build_nearest_field.h"

#include <openvdb/openvdb.h>
#include <openvdb/tools/Morphology.h>
#include <tbb/parallel_for.h>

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

// Phase 1: the voxel of every point, dilated by `radius` voxels over 26-neighbours.
openvdb::MaskGrid::Ptr dilatedTopology(const PointCloud& scan, const VoxelCoords& coordOf, int radius) {
  for (const Vec3f& p : scan.positions)
    if (std::abs(p.x() * coordOf.inv) > 1e8 || std::abs(p.y() * coordOf.inv) > 1e8 || std::abs(p.z() * coordOf.inv) > 1e8)
      throw InvalidArgument("buildNearestField: coordinates too large for the voxel size");
  openvdb::MaskGrid::Ptr grid = openvdb::MaskGrid::create(false);
  {
    auto acc = grid->getAccessor();
    for (const Vec3f& p : scan.positions) acc.setValueOn(coordOf(p));
  }
  openvdb::tools::dilateActiveValues(grid->tree(), radius, openvdb::tools::NN_FACE_EDGE_VERTEX,
                                     openvdb::tools::IGNORE_TILES);
  return grid;
}

// The grid's leaves, numbered in OpenVDB's iteration order.
struct Leaves {
  std::vector<openvdb::Coord> origin;  // index-space origin of each leaf (multiples of 8)
  openvdb::Coord bmin;                 // smallest leaf origin: block (0, 0, 0)
  std::vector<std::uint8_t> active;    // kVox per leaf: the voxel is in the dilated topology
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
Leaves flattenLeaves(const openvdb::MaskGrid& grid, float voxel, NearestField& f) {
  Leaves lv;
  std::vector<const openvdb::MaskTree::LeafNodeType*> leaf_ptr;
  openvdb::Coord bmin(std::numeric_limits<openvdb::Int32>::max()), bmax(std::numeric_limits<openvdb::Int32>::min());
  for (auto it = grid.tree().cbeginLeaf(); it; ++it) {
    const openvdb::Coord o = it->origin();
    lv.origin.push_back(o);
    leaf_ptr.push_back(&*it);
    bmin.minComponent(o);
    bmax.maxComponent(o);
  }
  lv.bmin = bmin;
  const std::size_t leaves = lv.size();
  for (int a = 0; a < 3; ++a) f.dims[static_cast<std::size_t>(a)] = (bmax[a] - bmin[a]) / kDim + 1;
  f.origin = Vec3f(static_cast<float>(bmin.x() * static_cast<double>(voxel)),
                   static_cast<float>(bmin.y() * static_cast<double>(voxel)),
                   static_cast<float>(bmin.z() * static_cast<double>(voxel)));
  const std::size_t cells = static_cast<std::size_t>(f.dims[0]) * f.dims[1] * f.dims[2];
  if (cells > (std::size_t{1} << 31)) throw InvalidArgument("buildNearestField: block table too large (scan extent)");
  f.block_table.assign(cells, -1);
  lv.active.assign(leaves * kVox, 0);
  for (std::size_t l = 0; l < leaves; ++l) {
    const auto b = lv.block(l);
    f.block_table[blockIndex(f, b[0], b[1], b[2])] = static_cast<std::int32_t>(l);
    for (auto v = leaf_ptr[l]->cbeginValueOn(); v; ++v) lv.active[l * kVox + v.pos()] = 1;
  }
  return lv;
}

// Voxel centre in the same float arithmetic as lookups (origin + (c + 0.5) * voxel, local coordinates).
Vec3f centre(const NearestField& f, int cx, int cy, int cz) {
  return Vec3f(f.origin.x() + (static_cast<float>(cx) + 0.5f) * f.voxel,
               f.origin.y() + (static_cast<float>(cy) + 0.5f) * f.voxel,
               f.origin.z() + (static_cast<float>(cz) + 0.5f) * f.voxel);
}

float dist2(const NearestField& f, const Vec3f& c, std::int32_t i) {
  const auto& p = f.points[static_cast<std::size_t>(i)];
  const float dx = p[0] - c.x(), dy = p[1] - c.y(), dz = p[2] - c.z();
  return dx * dx + dy * dy + dz * dz;
}

// Is point a a better entry than point b for the voxel centred at c (nearer, ties to the lower index;
// -1 is no point).
bool better(const NearestField& f, const Vec3f& c, std::int32_t a, std::int32_t b) {
  if (b < 0) return a >= 0;
  if (a < 0) return false;
  const float da = dist2(f, c, a), db = dist2(f, c, b);
  return da < db || (da == db && a < b);
}

// Phase 3a: each point's own voxel gets the point nearest to its centre, in point order (deterministic).
std::vector<std::int32_t> seedVoxels(const PointCloud& scan, const NearestField& f, const Leaves& lv,
                                     const VoxelCoords& coordOf) {
  std::vector<std::int32_t> cur(lv.size() * kVox, -1);
  for (std::size_t i = 0; i < scan.size(); ++i) {
    const openvdb::Coord c = coordOf(scan.positions[i]) - lv.bmin;
    const std::int32_t leaf = f.block_table[blockIndex(f, c.x() / kDim, c.y() / kDim, c.z() / kDim)];
    const std::size_t slot = static_cast<std::size_t>(leaf) * kVox + ((c.x() % kDim) * kDim + c.y() % kDim) * kDim + c.z() % kDim;
    if (better(f, centre(f, c.x(), c.y(), c.z()), static_cast<std::int32_t>(i), cur[slot])) cur[slot] = static_cast<std::int32_t>(i);
  }
  return cur;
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

// Phase 3b: `sweeps` Jacobi sweeps over `cur`. Each leaf copies its 10^3 neighbourhood (itself plus a
// one-voxel rim from the 26 neighbour leaves) into a padded block, so the 27-neighbour loop has no branches
// on leaf borders; a leaf none of whose 27 neighbour leaves changed in the previous sweep is skipped (it
// cannot change).
void propagate(const NearestField& f, const Leaves& lv, int sweeps, std::vector<std::int32_t>& cur) {
  const std::size_t leaves = lv.size();
  const std::vector<std::array<std::int32_t, 27>> nbr = neighbourLeaves(f, lv);
  std::vector<std::int32_t> next(cur);
  std::vector<std::uint8_t> changed(leaves, 1), changed_next(leaves, 0);
  constexpr int P = kDim + 2;
  for (int sweep = 0; sweep < sweeps; ++sweep) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, leaves, 8), [&](const tbb::blocked_range<std::size_t>& r) {
      std::int32_t pad[P][P][P];
      for (std::size_t l = r.begin(); l != r.end(); ++l) {
        bool dirty = false;
        for (const std::int32_t nl : nbr[l]) dirty = dirty || (nl >= 0 && changed[static_cast<std::size_t>(nl)]);
        changed_next[l] = 0;
        if (!dirty) continue;  // next already equals cur for this leaf
        for (int x = 0; x < P; ++x)
          for (int y = 0; y < P; ++y)
            for (int z = 0; z < P; ++z) {
              const int vx = x - 1, vy = y - 1, vz = z - 1;
              const int lx = vx < 0 ? 0 : (vx >= kDim ? 2 : 1);
              const int ly = vy < 0 ? 0 : (vy >= kDim ? 2 : 1);
              const int lz = vz < 0 ? 0 : (vz >= kDim ? 2 : 1);
              const std::int32_t nl = nbr[l][static_cast<std::size_t>(lx * 9 + ly * 3 + lz)];
              pad[x][y][z] = nl < 0 ? -1
                                    : cur[static_cast<std::size_t>(nl) * kVox +
                                          static_cast<std::size_t>((((vx + kDim) % kDim) * kDim + (vy + kDim) % kDim) * kDim + (vz + kDim) % kDim)];
            }
        const openvdb::Coord b = lv.origin[l] - lv.bmin;
        bool any = false;
        for (int i = 0; i < kDim; ++i)
          for (int j = 0; j < kDim; ++j)
            for (int k = 0; k < kDim; ++k) {
              const std::size_t slot = l * kVox + static_cast<std::size_t>((i * kDim + j) * kDim + k);
              if (!lv.active[slot]) continue;
              const Vec3f c = centre(f, b.x() + i, b.y() + j, b.z() + k);
              std::int32_t best = pad[i + 1][j + 1][k + 1];
              float best_d2 = best >= 0 ? dist2(f, c, best) : std::numeric_limits<float>::infinity();
              for (int dx = 0; dx < 3; ++dx)
                for (int dy = 0; dy < 3; ++dy)
                  for (int dz = 0; dz < 3; ++dz) {
                    const std::int32_t cand = pad[i + dx][j + dy][k + dz];
                    if (cand < 0 || cand == best) continue;
                    const float d = dist2(f, c, cand);
                    if (d < best_d2 || (d == best_d2 && cand < best)) {
                      best = cand;
                      best_d2 = d;
                    }
                  }
              if (best != cur[slot]) any = true;
              next[slot] = best;
            }
        changed_next[l] = any ? 1 : 0;
      }
    });
    // Leaves that changed copy their new values back; the others are identical in both buffers.
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, leaves, 8), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t l = r.begin(); l != r.end(); ++l)
        if (changed_next[l]) std::copy(next.begin() + static_cast<std::ptrdiff_t>(l * kVox),
                                       next.begin() + static_cast<std::ptrdiff_t>((l + 1) * kVox),
                                       cur.begin() + static_cast<std::ptrdiff_t>(l * kVox));
    });
    changed.swap(changed_next);
  }
}

// Phase 3c: the field's leaf_voxels, keeping only active voxels whose point is within the band of the centre.
void keepWithinBand(const Leaves& lv, const std::vector<std::int32_t>& cur, NearestField& f) {
  const float band2 = f.band * f.band;
  f.leaf_voxels.assign(cur.size(), -1);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, lv.size(), 8), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t l = r.begin(); l != r.end(); ++l) {
      const openvdb::Coord b = lv.origin[l] - lv.bmin;
      for (int i = 0; i < kDim; ++i)
        for (int j = 0; j < kDim; ++j)
          for (int k = 0; k < kDim; ++k) {
            const std::size_t slot = l * kVox + static_cast<std::size_t>((i * kDim + j) * kDim + k);
            const std::int32_t p = cur[slot];
            if (!lv.active[slot] || p < 0) continue;
            if (dist2(f, centre(f, b.x() + i, b.y() + j, b.z() + k), p) <= band2) f.leaf_voxels[slot] = p;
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

  openvdb::initialize();
  const VoxelCoords coordOf{1.0 / params.voxel};
  const int radius = static_cast<int>(std::ceil(static_cast<double>(params.band) * coordOf.inv + 0.5));
  const Leaves lv = flattenLeaves(*dilatedTopology(scan, coordOf, radius), params.voxel, f);
  std::vector<std::int32_t> cur = seedVoxels(scan, f, lv, coordOf);
  propagate(f, lv, radius, cur);
  keepWithinBand(lv, cur, f);

  for (const std::int32_t v : f.leaf_voxels) st.active_voxels += v >= 0 ? 1 : 0;
  st.leaves = lv.size();
  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (stats) *stats = st;
  return f;
}

}  // namespace rescan::vdb
