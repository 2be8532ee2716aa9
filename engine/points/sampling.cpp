// Poisson-disk subsampling and area-weighted mesh sampling (docs/stages.md, "Point levels and normals").
//
// Poisson disk: phase-group parallel dart throwing over the input points (Wei, "Parallel Poisson disk
// sampling", SIGGRAPH 2008). Points are bucketed into cubic cells slightly larger than the radius, so a
// conflicting pair always lies in neighbouring cells. The cells are split into 2x2x2 = 8 phases by the
// parity of their coordinates; two cells of one phase are at least one cell apart, so they can be
// processed at the same time without ever conflicting. Within a cell, candidates are tried in the seeded
// priority order hashIndex(seed, index) and kept when no kept point lies within the radius. Every
// decision depends only on the cell's own candidates and on cells of earlier phases, so the output is the
// same on any thread count.
#include "engine/points/sampling.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "engine/core/error.h"
#include "engine/core/random.h"
#include "engine/points/cell_grid.h"

namespace rescan::points {
namespace {

// First position p >= from with keys[p] >= target (keys ascending), by exponential then binary search.
std::size_t gallop(const std::vector<std::uint64_t>& keys, std::size_t from, std::uint64_t target) {
  const std::size_t n = keys.size();
  if (from >= n || keys[from] >= target) return from;
  std::size_t lo = from, step = 1, hi = from + 1;  // invariant: keys[lo] < target
  while (hi < n && keys[hi] < target) {
    lo = hi;
    step *= 2;
    hi = lo + step;
  }
  hi = std::min(hi, n);
  return static_cast<std::size_t>(std::lower_bound(keys.begin() + static_cast<std::ptrdiff_t>(lo) + 1,
                                                   keys.begin() + static_cast<std::ptrdiff_t>(hi), target) -
                                  keys.begin());
}

}  // namespace

std::vector<std::uint32_t> poissonDiskIndices(const PointCloud& cloud, const PoissonDiskParams& params) {
  if (!(params.radius > 0.f) || !std::isfinite(params.radius))
    throw InvalidArgument("poissonDisk: radius must be positive and finite, got " + std::to_string(params.radius));
  cloud.validate("poissonDisk");
  const std::size_t n = cloud.size();
  if (n == 0) return {};
  if (n > 0xFFFFFFFEu) throw InvalidArgument("poissonDisk: " + std::to_string(n) + " points exceed 2^32-1");

  // Cells a little wider than the radius: two points of same-phase cells are then more than `radius`
  // apart even after rounding, and a point's conflicts all lie in its 27 neighbouring cells.
  const detail::CellLayout layout =
      detail::makeLayout(cloud.positions, static_cast<double>(params.radius) * (1.0 + 1e-4), "poissonDisk");
  detail::SortedCells cells = detail::sortByCell(cloud.positions, layout);
  const std::size_t num_cells = cells.keys.size();

  // Priority order within each cell, and the candidates' positions in that order.
  const std::uint64_t seed = params.seed;
  std::vector<Vec3f> pos(n);
  std::array<std::vector<std::uint32_t>, 8> phase_cells;
  std::vector<std::uint8_t> phase_of(num_cells);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, num_cells, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t c = r.begin(); c != r.end(); ++c) {
      const auto first = cells.order.begin() + cells.begin[c], last = cells.order.begin() + cells.begin[c + 1];
      if (last - first > 1) {
        std::sort(first, last, [seed](std::uint32_t a, std::uint32_t b) {
          const std::uint64_t ha = hashIndex(seed, a), hb = hashIndex(seed, b);
          return ha < hb || (ha == hb && a < b);
        });
      }
      const auto xyz = layout.decode(cells.keys[c]);
      phase_of[c] = static_cast<std::uint8_t>((xyz[0] & 1) | ((xyz[1] & 1) << 1) | ((xyz[2] & 1) << 2));
    }
    // Gather the candidates' positions (a random read per point: prefetch a few ahead).
    const std::size_t jb = cells.begin[r.begin()], je = cells.begin[r.end()];
    for (std::size_t j = jb; j < je; ++j) {
      if (j + 16 < je) __builtin_prefetch(&cloud.positions[cells.order[j + 16]]);
      pos[j] = cloud.positions[cells.order[j]];
    }
  });
  for (std::size_t c = 0; c < num_cells; ++c) phase_cells[phase_of[c]].push_back(static_cast<std::uint32_t>(c));

  // Kept points of cell c: kept[begin[c] .. begin[c] + kept_count[c]). They overwrite the cell's own
  // candidates in `pos`: the k-th kept point is written at slot k, never past the candidate being tried.
  std::vector<Vec3f>& kept_pos = pos;
  std::vector<std::uint32_t> kept_count(num_cells, 0);
  std::vector<std::uint8_t> keep(n, 0);
  const float r2 = params.radius * params.radius;

  for (const auto& list : phase_cells) {
    // One phase: its cells write only their own kept_* slots and read only those of other phases' cells
    // (done in earlier phases), so the cells of a phase run concurrently without synchronisation.
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, list.size(), 256), [&](const tbb::blocked_range<std::size_t>& r) {
      // Neighbour cells are found row by row: the cells (x-1..x+1, y', z') are one contiguous run of the
      // sorted keys, starting at a key that grows with the cell's own key. A phase's cells are listed in
      // ascending key order, so each of the 9 rows keeps a cursor that only moves forward (galloping
      // search), which touches memory almost sequentially instead of hashing at random.
      std::size_t cursor[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
      std::uint32_t nb[27];
      for (std::size_t li = r.begin(); li != r.end(); ++li) {
        const std::uint32_t c = list[li];
        const auto xyz = layout.decode(cells.keys[c]);
        const std::int64_t x0 = std::max<std::int64_t>(xyz[0] - 1, 0), x1 = std::min(xyz[0] + 1, layout.dims[0] - 1);
        int num_nb = 0;
        for (int t = 0; t < 9; ++t) {
          const std::int64_t y = xyz[1] + t % 3 - 1, z = xyz[2] + t / 3 - 1;
          if (y < 0 || y >= layout.dims[1] || z < 0 || z >= layout.dims[2]) continue;
          const std::uint64_t last = layout.key(x1, y, z);
          cursor[t] = gallop(cells.keys, cursor[t], layout.key(x0, y, z));
          for (std::size_t o = cursor[t]; o < num_cells && cells.keys[o] <= last; ++o)
            if (o != c && kept_count[o] > 0) nb[num_nb++] = static_cast<std::uint32_t>(o);
        }
        const std::uint32_t b = cells.begin[c], e = cells.begin[c + 1];
        std::uint32_t own = 0;
        for (std::uint32_t j = b; j < e; ++j) {
          const Vec3f p = pos[j];
          bool free = true;
          for (std::uint32_t a = b; a < b + own && free; ++a) free = (kept_pos[a] - p).squaredNorm() >= r2;
          for (int t = 0; t < num_nb && free; ++t) {
            const std::uint32_t ob = cells.begin[nb[t]], oe = ob + kept_count[nb[t]];
            for (std::uint32_t a = ob; a < oe && free; ++a) free = (kept_pos[a] - p).squaredNorm() >= r2;
          }
          if (free) {
            kept_pos[b + own++] = p;
            keep[cells.order[j]] = 1;
          }
        }
        kept_count[c] = own;
      }
    });
  }

  std::vector<std::uint32_t> out;
  for (std::size_t i = 0; i < n; ++i)
    if (keep[i]) out.push_back(static_cast<std::uint32_t>(i));
  return out;
}

PointCloud poissonDisk(const PointCloud& cloud, const PoissonDiskParams& params) {
  const auto idx = poissonDiskIndices(cloud, params);
  return subset(cloud, idx);
}

PointLevels buildLevels(const PointCloud& cloud, std::uint64_t seed) {
  PointLevels out;
  const PointCloud* source = &cloud;
  for (int i = 0; i < 4; ++i) {
    // Each level draws its own priority order (a coarse level is not just the first picks of the finer one).
    out.level[i] = poissonDisk(*source, {.radius = out.radius[i], .seed = hashIndex(seed, static_cast<std::uint64_t>(i))});
    out.level[i].radius.assign(out.level[i].size(), out.radius[i]);
    source = &out.level[i];
  }
  return out;
}

// ---------------------------------------------------------------------------------------------------------
// Mesh sampling: face chosen by a seeded uniform draw on the cumulative area, point uniform on the face
// (u = 1 - sqrt(r1), v = sqrt(r1) (1 - r2), w = sqrt(r1) r2; Osada et al. 2002). Sample i uses only the
// stream hashIndex(seed, 3i + {0,1,2}), so samples are computed in parallel and the output is the same
// on any thread count.

PointCloud sampleMesh(const TriangleMesh& mesh, const MeshSampleParams& params) {
  if (!(params.density > 0.0) || !std::isfinite(params.density))
    throw InvalidArgument("sampleMesh: density must be positive and finite, got " + std::to_string(params.density));
  mesh.validate("sampleMesh");
  PointCloud out;
  if (mesh.faces.empty()) return out;
  const auto& V = mesh.vertices;
  if (const auto bad = firstNonFinite(V); bad >= 0)
    throw InvalidArgument("sampleMesh: vertex " + std::to_string(bad) + " has a non-finite coordinate");

  // Cumulative area over the non-degenerate faces (zero-area faces get no samples).
  std::vector<double> cum;
  std::vector<std::uint32_t> face_of;
  cum.reserve(mesh.faces.size());
  face_of.reserve(mesh.faces.size());
  double total = 0.0;
  for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
    const auto& t = mesh.faces[f];
    const Vec3d p0 = V.positions[t[0]].cast<double>();
    const double a = 0.5 * (V.positions[t[1]].cast<double>() - p0).cross(V.positions[t[2]].cast<double>() - p0).norm();
    if (!(a > 0.0)) continue;
    total += a;
    cum.push_back(total);
    face_of.push_back(static_cast<std::uint32_t>(f));
  }
  const double expected = std::round(total * params.density);
  if (expected > static_cast<double>(params.max_points))
    throw InvalidArgument("sampleMesh: area " + std::to_string(total) + " m^2 at density " + std::to_string(params.density) +
                          " /m^2 gives " + std::to_string(expected) + " points, over max_points " +
                          std::to_string(params.max_points));
  const auto n = static_cast<std::size_t>(expected);
  if (n == 0) return out;

  out.positions.resize(n);
  out.normals.resize(n);
  if (V.hasColors()) out.colors.resize(n);
  if (V.hasClasses()) out.class_id.resize(n);
  if (V.hasInstances()) out.instance_id.resize(n);
  const std::uint64_t seed = params.seed;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t i = r.begin(); i != r.end(); ++i) {
      const double pick = toUnit(hashIndex(seed, 3 * i)) * total;
      std::size_t k = static_cast<std::size_t>(std::upper_bound(cum.begin(), cum.end(), pick) - cum.begin());
      k = std::min(k, cum.size() - 1);
      const auto& t = mesh.faces[face_of[k]];
      const double s1 = std::sqrt(toUnit(hashIndex(seed, 3 * i + 1)));
      const double r2 = toUnit(hashIndex(seed, 3 * i + 2));
      const double w[3] = {1.0 - s1, s1 * (1.0 - r2), s1 * r2};
      const Vec3d p0 = V.positions[t[0]].cast<double>(), p1 = V.positions[t[1]].cast<double>(),
                  p2 = V.positions[t[2]].cast<double>();
      const Vec3d q = w[0] * p0 + w[1] * p1 + w[2] * p2;
      out.positions[i] = q.cast<float>();
      const Vec3d face_n = (p1 - p0).cross(p2 - p0).normalized();
      Vec3d nrm = face_n;
      if (V.hasNormals()) {
        const Vec3d blend = w[0] * V.normals[t[0]].cast<double>() + w[1] * V.normals[t[1]].cast<double>() +
                            w[2] * V.normals[t[2]].cast<double>();
        if (blend.allFinite() && blend.norm() > 1e-12) nrm = blend.normalized();
      }
      out.normals[i] = nrm.cast<float>();
      // Attributes from the nearest corner in distance (first on ties). On a skewed triangle this is not
      // always the corner of largest barycentric weight; the reference takes the farthest.
      const double d0 = (q - p0).squaredNorm(), d1 = (q - p1).squaredNorm(), d2 = (q - p2).squaredNorm();
      const std::size_t c = (d1 < d0 && d1 <= d2) ? 1 : (d2 < d0 && d2 < d1) ? 2 : 0;
      const std::uint32_t v = t[c];
      if (V.hasColors()) out.colors[i] = V.colors[v];
      if (V.hasClasses()) out.class_id[i] = V.class_id[v];
      if (V.hasInstances()) out.instance_id[i] = V.instance_id[v];
    }
  });
  return out;
}

}  // namespace rescan::points
