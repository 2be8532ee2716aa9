// Mean surface of oriented points (Rescan section 3.6, "fit a mean surface"; docs/transfer.md). The paper
// runs Poisson reconstruction; the reference's Poisson surface could be trimmed away on sparse scans and
// leave an empty model (docs/reference.md, "Fusion"). Here the surface is the zero set of an averaged signed
// distance (an MLS-style implicit: d(x) = sum w_p n_p.(x - p) / sum w_p over nearby points with agreeing
// normals), stored on the sparse OpenVDB topology around the points; the input points are moved onto its zero
// set and resampled, so it never invents surface away from data, and a failed fit falls back to the points.
#include "vdb/transfer/surface.h"

#include <openvdb/openvdb.h>
#include <openvdb/tools/Morphology.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <string>

#include "engine/core/error.h"
#include "engine/points/grid_index.h"
#include "engine/points/sampling.h"

namespace rescan::vdb {
namespace {

void initOpenVdb() {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
}

void checkParams(const SurfaceParams& p) {
  auto positive = [](float v, const char* name) {
    if (!(v > 0.f) || !std::isfinite(v)) throw InvalidArgument(std::string("fitSurface: ") + name + " must be finite and > 0, got " + std::to_string(v));
  };
  positive(p.voxel, "voxel");
  positive(p.support_radius, "support_radius");
  positive(p.spacing, "spacing");
  positive(p.coverage_distance, "coverage_distance");
  if (!(p.normal_agreement_cos >= -1.f && p.normal_agreement_cos <= 1.f))
    throw InvalidArgument("fitSurface: normal_agreement_cos must be in [-1, 1], got " + std::to_string(p.normal_agreement_cos));
  if (!(p.min_coverage >= 0.0 && p.min_coverage <= 1.0))
    throw InvalidArgument("fitSurface: min_coverage must be in [0, 1], got " + std::to_string(p.min_coverage));
  if (p.max_points == 0) throw InvalidArgument("fitSurface: max_points must be > 0");
}

// Poisson-disk resampling at `spacing`, growing the spacing until at most max_points remain (bounded:
// a few rounds, then a deterministic stride). Sets the radius attribute.
PointCloud resample(const PointCloud& cloud, float spacing, std::size_t max_points, std::uint64_t seed, float& used) {
  used = spacing;
  PointCloud out = points::poissonDisk(cloud, {spacing, seed});
  for (int round = 0; round < 6 && out.size() > max_points; ++round) {
    used *= std::sqrt(static_cast<float>(out.size()) / static_cast<float>(max_points)) * 1.05f;
    out = points::poissonDisk(cloud, {used, seed});
  }
  if (out.size() > max_points) {
    std::vector<std::uint32_t> keep;
    keep.reserve(max_points);
    for (std::size_t k = 0; k < max_points; ++k) keep.push_back(static_cast<std::uint32_t>(k * out.size() / max_points));
    out = subset(out, keep);
  }
  out.radius.assign(out.size(), used);
  return out;
}

double coverageOf(const PointCloud& input, const PointCloud& surface, const SurfaceParams& p) {
  if (surface.empty()) return 0.0;
  PointCloud probe;
  probe.positions = input.positions;
  probe = points::poissonDisk(probe, {p.spacing, p.seed});
  const auto index = points::GridIndex::forNearest(surface.positions, p.coverage_distance);
  std::size_t covered = 0;
  points::Neighbor nb;
  for (const auto& q : probe.positions) covered += index.nearest(q, p.coverage_distance, nb) ? 1 : 0;
  return probe.empty() ? 0.0 : static_cast<double>(covered) / static_cast<double>(probe.size());
}

}  // namespace

SurfaceResult fitSurface(const PointCloud& in, const SurfaceParams& p) {
  checkParams(p);
  in.validate("fitSurface input");
  if (in.empty()) throw InvalidArgument("fitSurface: empty point cloud");
  if (!in.hasNormals()) throw InvalidArgument("fitSurface: the points have no normals");
  PointCloud pts;
  pts.positions = in.positions;
  pts.normals.resize(in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    if (!in.positions[i].allFinite()) throw InvalidArgument("fitSurface: point " + std::to_string(i) + " is not finite");
    const float len = in.normals[i].norm();
    if (!std::isfinite(len) || !(len > 1e-6f)) throw InvalidArgument("fitSurface: normal " + std::to_string(i) + " is zero or not finite");
    pts.normals[i] = in.normals[i] / len;
  }
  // Colours ride along: every sample below is an input point (moved, or kept by the resampling), so it
  // keeps that point's colour. They take no part in the geometry.
  pts.colors = in.colors;

  SurfaceResult res;
  auto fallback = [&](std::string why) {
    res.ok = false;
    res.reason = std::move(why);
    res.surface = resample(pts, p.spacing, p.max_points, p.seed, res.spacing);
    res.coverage = coverageOf(pts, res.surface, p);
    return res;
  };

  // Sparse topology: the voxel of every point and its 26 neighbours (every corner of the interpolation
  // cell around a point is then active).
  initOpenVdb();
  const double h = p.voxel;
  const Aabb box = bounds(pts);
  const double extent = static_cast<double>((box.max - box.min).maxCoeff()) / h;
  if (!(extent < 4.0e6)) return fallback("extent too large for the voxel size");
  const auto voxelOf = [&](const Vec3f& x) {
    return openvdb::Coord(static_cast<int>(std::floor(x.x() / h)), static_cast<int>(std::floor(x.y() / h)),
                          static_cast<int>(std::floor(x.z() / h)));
  };
  openvdb::Int32Grid::Ptr slots = openvdb::Int32Grid::create(-1);  // voxel -> index into the value arrays
  {
    auto acc = slots->getAccessor();
    for (const auto& x : pts.positions) acc.setValueOn(voxelOf(x));
  }
  openvdb::tools::dilateActiveValues(slots->tree(), 1, openvdb::tools::NN_FACE_EDGE_VERTEX, openvdb::tools::IGNORE_TILES);
  const auto active = slots->tree().activeVoxelCount();
  res.active_voxels = static_cast<std::size_t>(active);
  if (active > p.max_voxels) return fallback("too many active voxels (" + std::to_string(active) + ")");
  std::vector<openvdb::Coord> voxels;
  voxels.reserve(static_cast<std::size_t>(active));
  for (auto it = slots->tree().cbeginValueOn(); it; ++it)
    if (it.isVoxelValue()) voxels.push_back(it.getCoord());
  // The tree's own order (leaf by leaf, each in index order): fixed for a given topology, and each voxel
  // below writes only its own slot, so no result depends on it; leaf by leaf, neighbouring voxels query
  // neighbouring points one after the other.
  {
    auto acc = slots->getAccessor();
    for (std::size_t v = 0; v < voxels.size(); ++v) acc.setValueOn(voxels[v], static_cast<std::int32_t>(v));
  }

  // The averaged signed distance and mean normal at every voxel centre. The points that enter a voxel's
  // mean are those whose normal agrees with its nearest point's (the two faces of a thin board do not
  // cancel). Each voxel writes only its own slot: deterministic in parallel.
  const points::GridIndex index(pts.positions, p.support_radius);
  const float sigma = 0.5f * p.support_radius;
  const float inv2s2 = 1.f / (2.f * sigma * sigma);
  std::vector<float> dist(voxels.size(), 0.f);
  std::vector<Vec3f> vnormal(voxels.size(), Vec3f::Zero());
  std::vector<std::uint8_t> valid(voxels.size(), 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, voxels.size(), 256), [&](const tbb::blocked_range<std::size_t>& r) {
    std::vector<points::Neighbor> nb;
    for (std::size_t v = r.begin(); v != r.end(); ++v) {
      const openvdb::Coord& c = voxels[v];
      const Vec3f x(static_cast<float>((c.x() + 0.5) * h), static_cast<float>((c.y() + 0.5) * h), static_cast<float>((c.z() + 0.5) * h));
      index.radiusUnsorted(x, p.support_radius, nb);
      if (nb.empty()) continue;
      // The nearest point (ties: the lowest index) gives the reference normal; the sums below run in the
      // index's order, which is fixed, so the result does not depend on the thread count.
      const Vec3f& nref = pts.normals[std::min_element(nb.begin(), nb.end(), points::closer)->index];
      double wsum = 0.0, dsum = 0.0;
      Vec3d nsum = Vec3d::Zero();
      for (const auto& q : nb) {
        const Vec3f& n = pts.normals[q.index];
        if (n.dot(nref) < p.normal_agreement_cos) continue;
        const double w = std::exp(-static_cast<double>(q.dist2 * inv2s2));
        wsum += w;
        dsum += w * static_cast<double>(n.dot(x - pts.positions[q.index]));
        nsum += w * n.cast<double>();
      }
      if (!(wsum > 0.0) || nsum.norm() < 0.3 * wsum) continue;  // normals cancel: no consistent surface here
      dist[v] = static_cast<float>(dsum / wsum);
      vnormal[v] = nsum.normalized().cast<float>();
      valid[v] = 1;
    }
  });

  // Level-set sampling: every input point moves onto the zero set of the trilinearly interpolated field
  // along the interpolated mean normal (corners whose normal disagrees with the point's are left out).
  // Samples therefore stay where the data is: open borders neither grow nor erode when a model is
  // fitted again and again, and holes are not invented over.
  PointCloud candidates;
  candidates.positions.resize(pts.size());
  candidates.normals.resize(pts.size());
  candidates.colors = pts.colors;  // candidate i is input point i
  std::size_t projected = 0;
  {
    std::vector<std::uint8_t> moved(pts.size(), 0);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, pts.size(), 512), [&](const tbb::blocked_range<std::size_t>& r) {
      auto acc = slots->getConstAccessor();
      for (std::size_t i = r.begin(); i != r.end(); ++i) {
        const Vec3f& x = pts.positions[i];
        const Vec3f& nx = pts.normals[i];
        const Vec3d g = (x.cast<double>() / h).array() - 0.5;
        const openvdb::Coord base(static_cast<int>(std::floor(g.x())), static_cast<int>(std::floor(g.y())), static_cast<int>(std::floor(g.z())));
        const Vec3d f(g.x() - base.x(), g.y() - base.y(), g.z() - base.z());
        double wsum = 0.0, dsum = 0.0;
        Vec3d nsum = Vec3d::Zero();
        for (int corner = 0; corner < 8; ++corner) {
          const int dx = corner & 1, dy = (corner >> 1) & 1, dz = (corner >> 2) & 1;
          const std::int32_t slot = acc.getValue(base.offsetBy(dx, dy, dz));
          if (slot < 0 || !valid[static_cast<std::size_t>(slot)]) continue;
          const auto s_ = static_cast<std::size_t>(slot);
          if (vnormal[s_].dot(nx) < p.normal_agreement_cos) continue;
          const double w = (dx ? f.x() : 1.0 - f.x()) * (dy ? f.y() : 1.0 - f.y()) * (dz ? f.z() : 1.0 - f.z());
          wsum += w;
          dsum += w * dist[s_];
          nsum += w * vnormal[s_].cast<double>();
        }
        candidates.positions[i] = x;
        candidates.normals[i] = nx;
        if (wsum < 0.5 || nsum.norm() < 1e-6) continue;  // too little agreeing field: the point stays as it is
        const Vec3f n = nsum.normalized().cast<float>();
        candidates.positions[i] = x - static_cast<float>(dsum / wsum) * n;
        candidates.normals[i] = n;
        moved[i] = 1;
      }
    });
    for (const auto m : moved) projected += m;
  }
  if (projected == 0) return fallback("no point could be projected onto the mean surface");
  PointCloud surface = resample(candidates, p.spacing, p.max_points, p.seed, res.spacing);
  const double cov = coverageOf(pts, surface, p);
  if (surface.empty() || cov < p.min_coverage) {
    const std::string why = "surface covers " + std::to_string(cov) + " of the input (< " + std::to_string(p.min_coverage) + ")";
    return fallback(why);
  }
  res.ok = true;
  res.reason.clear();
  res.coverage = cov;
  res.surface = std::move(surface);
  return res;
}

}  // namespace rescan::vdb
