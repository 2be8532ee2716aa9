// Normal estimation: the normal of a point is the eigenvector of the smallest eigenvalue of the covariance
// of its k nearest neighbours (PCA; Hoppe et al., SIGGRAPH 1992). PCA leaves the sign open; orientation
// follows the reference's room heuristic: near-horizontal surfaces face up, the rest face the sensor
// (when known) or the vertical axis through the room centre.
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

}  // namespace

NormalResult estimateNormals(PointCloud& cloud, const NormalParams& params) {
  if (params.k < 3) throw InvalidArgument("estimateNormals: k must be at least 3, got " + std::to_string(params.k));
  if (!(params.max_radius > 0.f) || !std::isfinite(params.max_radius))
    throw InvalidArgument("estimateNormals: max_radius must be positive and finite, got " + std::to_string(params.max_radius));
  if (!(params.up_cos >= 0.f && params.up_cos <= 1.f))
    throw InvalidArgument("estimateNormals: up_cos must be in [0, 1], got " + std::to_string(params.up_cos));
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
