// Normal estimation: the normal of a point is the eigenvector of the smallest eigenvalue of the covariance
// of its k nearest neighbours (PCA; Hoppe et al., SIGGRAPH 1992). PCA leaves the sign open; orientation
// follows the reference's room heuristic: near-horizontal surfaces face up, the rest face the sensor
// (when known), the open side of the surface, or the vertical axis through the room centre.
#include "engine/points/normals.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "engine/core/error.h"
#include "engine/points/cell_grid.h"
#include "engine/points/grid_index.h"

namespace rescan::points {
namespace {

// The unit normal of the neighbourhood, or false when it has no plane (fewer than 3 points, or all coincide).
bool pcaNormal(std::span<const Vec3f> pts, const Vec3f& q, std::span<const Neighbor> nb, Vec3d& normal) {
  if (nb.size() < 3) return false;
  // Centred on q for precision; sums in the neighbours' (dist2, index) order, so the result is reproducible.
  Vec3d mean = Vec3d::Zero();
  for (const auto& m : nb) mean += (pts[m.index] - q).cast<double>();
  mean /= static_cast<double>(nb.size());
  Mat3d cov = Mat3d::Zero();
  for (const auto& m : nb) {
    const Vec3d d = (pts[m.index] - q).cast<double>() - mean;
    cov.noalias() += d * d.transpose();
  }
  const double scale = cov.trace();
  if (!(scale > 1e-24)) return false;
  cov /= scale;
  Eigen::SelfAdjointEigenSolver<Mat3d> es;
  es.computeDirect(cov);
  Vec3d n = es.eigenvectors().col(0);
  if (!n.allFinite() || std::abs(n.norm() - 1.0) > 1e-6) {
    es.compute(cov);  // the iterative solver as a fallback for the rare ill-conditioned closed form
    n = es.eigenvectors().col(0);
  }
  if (!n.allFinite() || !(n.norm() > 0.5)) return false;
  normal = n.normalized();
  return true;
}

// Occupancy of the scan for the open-side walk: 3D cells holding points, x-z columns holding points (the
// room's footprint: outside the walls nothing was scanned), and the floor height.
class Occupancy {
 public:
  // `instance`: per point, or empty (an unlabelled scan).
  Occupancy(std::span<const Vec3f> pts, std::span<const std::int32_t> instance, float cell) : inv_(1.0 / cell) {
    std::vector<float> ys;
    ys.reserve(pts.size() / 16 + 1);
    for (std::size_t i = 0; i < pts.size(); ++i) {
      cells_.push_back(key(pts[i], true));
      columns_.push_back(key(pts[i], false));
      if (i % 16 == 0) ys.push_back(pts[i].y());
    }
    for (auto* v : {&cells_, &columns_}) {
      std::sort(v->begin(), v->end());
      v->erase(std::unique(v->begin(), v->end()), v->end());
    }
    cell_hash_.build(cells_);
    column_hash_.build(columns_);
    if (instance.empty()) return;
    // Each labelled object's own cells.
    std::vector<std::pair<std::int32_t, std::uint64_t>> own;
    for (std::size_t i = 0; i < pts.size(); ++i)
      if (instance[i] >= 0) own.push_back({instance[i], key(pts[i], true)});
    std::sort(own.begin(), own.end());
    own.erase(std::unique(own.begin(), own.end()), own.end());
    for (std::size_t b = 0, e = 0; b < own.size(); b = e) {
      std::vector<std::uint64_t> keys;
      for (e = b; e < own.size() && own[e].first == own[b].first; ++e) keys.push_back(own[e].second);
      ids_.push_back(own[b].first);
      own_.emplace_back().build(keys);
    }
    std::nth_element(ys.begin(), ys.begin() + static_cast<std::ptrdiff_t>(ys.size() / 100), ys.end());
    floor_ = ys[ys.size() / 100];  // the 1st percentile of the heights: the floor
  }
  // How open the side of p along d (unit) is, walking at cell steps from 2 cells off to `reach`: the
  // distance to the first occupied cell, 0 when the walk leaves the room first, reach + cell when it
  // meets nothing.
  float openness(const Vec3f& p, const Vec3f& d, float cell, float reach) const {
    for (float t = 2.f * cell; t <= reach; t += cell) {
      const Vec3f q = p + t * d;
      if (q.y() < floor_ - cell || column_hash_.find(key(q, false)) < 0) return 0.f;
      if (cell_hash_.find(key(q, true)) >= 0) return t;
    }
    return reach + cell;
  }
  // The same walk against the cells of the object `id` alone (reach + cell when it has none there, or no
  // cells at all): how far the side runs before it meets the object's own far side.
  float ownOpenness(const Vec3f& p, const Vec3f& d, std::int32_t id, float cell, float reach) const {
    const auto it = std::lower_bound(ids_.begin(), ids_.end(), id);
    if (it == ids_.end() || *it != id) return reach + cell;
    const detail::CellHash& h = own_[static_cast<std::size_t>(it - ids_.begin())];
    for (float t = 2.f * cell; t <= reach; t += cell)
      if (h.find(key(p + t * d, true)) >= 0) return t;
    return reach + cell;
  }

 private:
  std::uint64_t key(const Vec3f& p, bool with_y) const {
    const auto c = [&](float v) { return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(v * inv_)) + (1 << 20)) & 0x1FFFFF; };
    return c(p.x()) | (c(p.z()) << 21) | (with_y ? c(p.y()) << 42 : 0);
  }
  double inv_;
  float floor_ = 0.f;
  std::vector<std::uint64_t> cells_, columns_;  // sorted distinct keys
  detail::CellHash cell_hash_, column_hash_;
  std::vector<std::int32_t> ids_;          // labelled objects, ascending
  std::vector<detail::CellHash> own_;      // their own cells
};

}  // namespace

NormalResult estimateNormals(PointCloud& cloud, const NormalParams& params) {
  if (params.k < 3) throw InvalidArgument("estimateNormals: k must be at least 3, got " + std::to_string(params.k));
  if (!(params.max_radius > 0.f) || !std::isfinite(params.max_radius))
    throw InvalidArgument("estimateNormals: max_radius must be positive and finite, got " + std::to_string(params.max_radius));
  if (!(params.up_cos >= 0.f && params.up_cos <= 1.f))
    throw InvalidArgument("estimateNormals: up_cos must be in [0, 1], got " + std::to_string(params.up_cos));
  if (!(params.open_cell > 0.f) || !std::isfinite(params.open_cell) || !(params.open_reach > 0.f) ||
      !std::isfinite(params.open_reach) || !(params.open_margin >= 0.f) || !std::isfinite(params.open_margin))
    throw InvalidArgument("estimateNormals: open_cell and open_reach must be positive and finite, open_margin >= 0");
  if (params.viewpoint && !params.viewpoint->allFinite())
    throw InvalidArgument("estimateNormals: viewpoint is not finite");
  cloud.validate("estimateNormals");
  const std::size_t n = cloud.size();
  cloud.normals.assign(n, Vec3f::UnitY());
  NormalResult result;
  if (n == 0) return result;

  // Cell size: about k/2 points per occupied cell, so the first knn pass (the 27 cells around the query)
  // usually holds k points without scanning far too many. Start at a quarter of max_radius (about 6
  // points per cell for a 1 cm surface) and rescale once for a much denser or sparser cloud, assuming
  // surface samples (occupancy grows with the square of the cell).
  const std::span<const Vec3f> pts = cloud.positions;
  float cell = params.max_radius / 4.f;
  std::optional<GridIndex> grid(std::in_place, pts, cell);
  {
    const double mean = static_cast<double>(n) / static_cast<double>(grid->cellCount());
    const double target = std::max(4.0, static_cast<double>(params.k) / 2.0);
    if (mean < target / 4.0 || mean > target * 4.0) {
      const float rescaled = std::clamp(cell * static_cast<float>(std::sqrt(target / mean)), params.max_radius / 64.f,
                                        params.max_radius);
      if (rescaled != cell) grid.emplace(pts, rescaled);
    }
  }

  const Vec3f centre = bounds(cloud).center();
  std::optional<Occupancy> occupancy;
  const std::span<const std::int32_t> instance =
      cloud.hasInstances() ? std::span<const std::int32_t>(cloud.instance_id) : std::span<const std::int32_t>();
  if (params.open_side && !params.viewpoint) occupancy.emplace(pts, instance, params.open_cell);
  std::vector<std::uint8_t> estimated(n, 0);
  // Points are visited in the grid's cell order for cache locality; each result depends only on its own
  // point, so the visiting order (and the thread count) does not change the output.
  const std::span<const std::uint32_t> visit = grid->cellOrder();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024), [&](const tbb::blocked_range<std::size_t>& r) {
    std::vector<Neighbor> nb;
    nb.reserve(4 * params.k);
    for (std::size_t v = r.begin(); v != r.end(); ++v) {
      const std::size_t i = visit[v];
      const Vec3f& p = pts[i];
      grid->knn(p, params.k, params.max_radius, nb);
      Vec3d nrm;
      if (!pcaNormal(pts, p, nb, nrm)) continue;  // stays +Y, counted as a fallback
      estimated[i] = 1;
      double side;
      if (std::abs(nrm.y()) > static_cast<double>(params.up_cos)) {
        side = nrm.y();
      } else if (params.viewpoint) {
        side = nrm.dot((*params.viewpoint - p).cast<double>());
      } else {
        side = nrm.x() * (static_cast<double>(centre.x()) - p.x()) + nrm.z() * (static_cast<double>(centre.z()) - p.z());
        if (occupancy) {
          const Vec3f d = nrm.cast<float>();
          const float plus = occupancy->openness(p, d, params.open_cell, params.open_reach);
          const float minus = occupancy->openness(p, -d, params.open_cell, params.open_reach);
          if (std::abs(plus - minus) > params.open_margin) side = plus - minus;
          if (!instance.empty() && instance[i] >= 0) {  // a labelled object: away from its own far side first
            const float own_plus = occupancy->ownOpenness(p, d, instance[i], params.open_cell, params.open_reach);
            const float own_minus = occupancy->ownOpenness(p, -d, instance[i], params.open_cell, params.open_reach);
            const float none = params.open_reach + params.open_cell;  // met none of its own cells
            if ((own_plus == none) != (own_minus == none)) side = own_plus - own_minus;
          }
        }
      }
      if (side < 0.0) nrm = -nrm;
      cloud.normals[i] = nrm.cast<float>().normalized();
    }
  });
  for (std::size_t i = 0; i < n; ++i) result.estimated += estimated[i];
  result.fallback = n - result.estimated;
  return result;
}

}  // namespace rescan::points
