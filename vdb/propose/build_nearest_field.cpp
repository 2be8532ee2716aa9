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
#include <chrono>
#include <cmath>
#include <limits>
#include <string>

#include "engine/core/error.h"

namespace rescan::vdb {
namespace {

constexpr int kDim = kNearestFieldLeafDim;
constexpr int kVox = kNearestFieldLeafVoxels;

}  // namespace

NearestField buildNearestField(const PointCloud& scan, const NearestFieldParams& params, NearestFieldStats* stats) {
  const auto t0 = std::chrono::steady_clock::now();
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

  NearestField f;
  f.voxel = params.voxel;
  f.band = params.band;
  NearestFieldStats st;
  if (scan.empty()) {
    if (stats) *stats = st;
    return f;
  }
  f.points.resize(scan.size());
  f.normals.resize(scan.size());
  for (std::size_t i = 0; i < scan.size(); ++i) {
    const Vec3f& p = scan.positions[i];
    const Vec3f& n = scan.normals[i];
    f.points[i] = {p.x(), p.y(), p.z(), 0.f};
    f.normals[i] = {n.x(), n.y(), n.z(), 0.f};
  }

  // 1. Topology in OpenVDB index space (voxel c covers [c, c+1) * voxel in world coordinates).
  openvdb::initialize();
  const double inv = 1.0 / params.voxel;
  const auto coordOf = [&](const Vec3f& p) {
    return openvdb::Coord(static_cast<openvdb::Int32>(std::floor(p.x() * inv)),
                          static_cast<openvdb::Int32>(std::floor(p.y() * inv)),
                          static_cast<openvdb::Int32>(std::floor(p.z() * inv)));
  };
  for (const Vec3f& p : scan.positions)
    if (std::abs(p.x() * inv) > 1e8 || std::abs(p.y() * inv) > 1e8 || std::abs(p.z() * inv) > 1e8)
      throw InvalidArgument("buildNearestField: coordinates too large for the voxel size");
  openvdb::MaskGrid::Ptr grid = openvdb::MaskGrid::create(false);
  {
    auto acc = grid->getAccessor();
    for (const Vec3f& p : scan.positions) acc.setValueOn(coordOf(p));
  }
  const int radius = static_cast<int>(std::ceil(static_cast<double>(params.band) * inv + 0.5));
  openvdb::tools::dilateActiveValues(grid->tree(), radius, openvdb::tools::NN_FACE_EDGE_VERTEX,
                                     openvdb::tools::IGNORE_TILES);

  // 2. Leaves -> block table. Leaf origins are multiples of 8.
  std::vector<openvdb::Coord> leaf_origin;
  std::vector<const openvdb::MaskTree::LeafNodeType*> leaf_ptr;
  openvdb::Coord bmin(std::numeric_limits<openvdb::Int32>::max()), bmax(std::numeric_limits<openvdb::Int32>::min());
  for (auto it = grid->tree().cbeginLeaf(); it; ++it) {
    const openvdb::Coord o = it->origin();
    leaf_origin.push_back(o);
    leaf_ptr.push_back(&*it);
    bmin.minComponent(o);
    bmax.maxComponent(o);
  }
  const std::size_t leaves = leaf_origin.size();
  for (int a = 0; a < 3; ++a) f.dims[static_cast<std::size_t>(a)] = (bmax[a] - bmin[a]) / kDim + 1;
  f.origin = Vec3f(static_cast<float>(bmin.x() * static_cast<double>(params.voxel)),
                   static_cast<float>(bmin.y() * static_cast<double>(params.voxel)),
                   static_cast<float>(bmin.z() * static_cast<double>(params.voxel)));
  const std::size_t cells = static_cast<std::size_t>(f.dims[0]) * f.dims[1] * f.dims[2];
  if (cells > (std::size_t{1} << 31)) throw InvalidArgument("buildNearestField: block table too large (scan extent)");
  f.block_table.assign(cells, -1);
  const auto blockIndex = [&](int bx, int by, int bz) {
    return (static_cast<std::size_t>(bx) * f.dims[1] + by) * f.dims[2] + bz;
  };
  std::vector<std::uint8_t> active(leaves * kVox, 0);
  for (std::size_t l = 0; l < leaves; ++l) {
    const openvdb::Coord b = (leaf_origin[l] - bmin);
    f.block_table[blockIndex(b.x() / kDim, b.y() / kDim, b.z() / kDim)] = static_cast<std::int32_t>(l);
    for (auto v = leaf_ptr[l]->cbeginValueOn(); v; ++v) active[l * kVox + v.pos()] = 1;
  }
  grid.reset();

  // Voxel centre in the same float arithmetic as lookups (origin + (c + 0.5) * voxel, local coordinates).
  const auto centre = [&](int cx, int cy, int cz) {
    return Vec3f(f.origin.x() + (static_cast<float>(cx) + 0.5f) * f.voxel,
                 f.origin.y() + (static_cast<float>(cy) + 0.5f) * f.voxel,
                 f.origin.z() + (static_cast<float>(cz) + 0.5f) * f.voxel);
  };
  const auto dist2 = [&](const Vec3f& c, std::int32_t i) {
    const auto& p = f.points[static_cast<std::size_t>(i)];
    const float dx = p[0] - c.x(), dy = p[1] - c.y(), dz = p[2] - c.z();
    return dx * dx + dy * dy + dz * dz;
  };
  const auto better = [&](const Vec3f& c, std::int32_t a, std::int32_t b) {  // is a better than b
    if (b < 0) return a >= 0;
    if (a < 0) return false;
    const float da = dist2(c, a), db = dist2(c, b);
    return da < db || (da == db && a < b);
  };

  // 3. Seeds, in point order (deterministic).
  std::vector<std::int32_t> cur(leaves * kVox, -1);
  for (std::size_t i = 0; i < scan.size(); ++i) {
    const openvdb::Coord c = coordOf(scan.positions[i]) - bmin;
    const std::int32_t leaf = f.block_table[blockIndex(c.x() / kDim, c.y() / kDim, c.z() / kDim)];
    const std::size_t slot = static_cast<std::size_t>(leaf) * kVox + ((c.x() % kDim) * kDim + c.y() % kDim) * kDim + c.z() % kDim;
    if (better(centre(c.x(), c.y(), c.z()), static_cast<std::int32_t>(i), cur[slot])) cur[slot] = static_cast<std::int32_t>(i);
  }
  // Neighbour leaves of each leaf (3x3x3, -1 where absent).
  std::vector<std::array<std::int32_t, 27>> nbr(leaves);
  for (std::size_t l = 0; l < leaves; ++l) {
    const openvdb::Coord b = leaf_origin[l] - bmin;
    const int bx = b.x() / kDim, by = b.y() / kDim, bz = b.z() / kDim;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const int x = bx + dx, y = by + dy, z = bz + dz;
          const bool in = x >= 0 && y >= 0 && z >= 0 && x < f.dims[0] && y < f.dims[1] && z < f.dims[2];
          nbr[l][static_cast<std::size_t>((dx + 1) * 9 + (dy + 1) * 3 + dz + 1)] = in ? f.block_table[blockIndex(x, y, z)] : -1;
        }
  }
  // Jacobi sweeps. Each leaf copies its 10^3 neighbourhood (itself plus a one-voxel rim from the 26
  // neighbour leaves) into a padded block, so the 27-neighbour loop has no branches on leaf borders; a
  // leaf none of whose 27 neighbour leaves changed in the previous sweep is skipped (it cannot change).
  std::vector<std::int32_t> next(cur);
  std::vector<std::uint8_t> changed(leaves, 1), changed_next(leaves, 0);
  constexpr int P = kDim + 2;
  for (int sweep = 0; sweep < radius; ++sweep) {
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
        const openvdb::Coord b = leaf_origin[l] - bmin;
        bool any = false;
        for (int i = 0; i < kDim; ++i)
          for (int j = 0; j < kDim; ++j)
            for (int k = 0; k < kDim; ++k) {
              const std::size_t slot = l * kVox + static_cast<std::size_t>((i * kDim + j) * kDim + k);
              if (!active[slot]) continue;
              const Vec3f c = centre(b.x() + i, b.y() + j, b.z() + k);
              std::int32_t best = pad[i + 1][j + 1][k + 1];
              float best_d2 = best >= 0 ? dist2(c, best) : std::numeric_limits<float>::infinity();
              for (int dx = 0; dx < 3; ++dx)
                for (int dy = 0; dy < 3; ++dy)
                  for (int dz = 0; dz < 3; ++dz) {
                    const std::int32_t cand = pad[i + dx][j + dy][k + dz];
                    if (cand < 0 || cand == best) continue;
                    const float d = dist2(c, cand);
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
  // Keep only active voxels whose point is within the band of the centre.
  const float band2 = params.band * params.band;
  f.leaf_voxels.assign(cur.size(), -1);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, leaves, 8), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t l = r.begin(); l != r.end(); ++l) {
      const openvdb::Coord b = leaf_origin[l] - bmin;
      for (int i = 0; i < kDim; ++i)
        for (int j = 0; j < kDim; ++j)
          for (int k = 0; k < kDim; ++k) {
            const std::size_t slot = l * kVox + static_cast<std::size_t>((i * kDim + j) * kDim + k);
            const std::int32_t p = cur[slot];
            if (!active[slot] || p < 0) continue;
            if (dist2(centre(b.x() + i, b.y() + j, b.z() + k), p) <= band2) f.leaf_voxels[slot] = p;
          }
    }
  });
  for (const std::int32_t v : f.leaf_voxels) st.active_voxels += v >= 0 ? 1 : 0;
  st.leaves = leaves;
  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (stats) *stats = st;
  return f;
}

}  // namespace rescan::vdb
