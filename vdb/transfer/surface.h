#pragma once
// Mean-surface fitting for geometry fusion (Rescan section 3.6; the paper uses Poisson reconstruction).
// Oriented points -> an averaged signed distance field on a sparse OpenVDB grid (each voxel near the
// points holds the Gaussian-weighted mean of n_p . (x - p) over the points p around it whose normals
// agree, and their mean normal) -> the zero level set sampled by moving every input point onto it along
// the interpolated mean normal -> Poisson-disk resampling with normals (and the points' colours). Samples stay where data is: holes
// are not filled, open borders neither grow nor erode when a model is re-fitted step after step. OpenVDB stays in vdb/transfer/surface*.cpp; this header speaks core types only.
#include <cstdint>
#include <string>

#include "engine/core/point_cloud.h"

namespace rescan::vdb {

struct SurfaceParams {
  float voxel = 0.01f;              // metres: SDF voxel size
  float support_radius = 0.03f;     // metres: points within this of a voxel centre enter its mean distance
  float spacing = 0.01f;            // metres: Poisson-disk radius of the output (uniform resampling)
  float normal_agreement_cos = 0.5f;  // a point enters a voxel's mean only if n . n_nearest >= this (thin parts)
  float coverage_distance = 0.02f;  // metres: an input point is covered when an output point is this close
  double min_coverage = 0.9;        // fraction of input points covered below this: the fit failed
  std::size_t max_points = 200'000; // output cap (spacing grows until it fits)
  std::size_t max_voxels = 20'000'000;  // more active voxels than this: the fit is refused (fallback)
  std::uint64_t seed = 0;           // Poisson-disk order
};

struct SurfaceResult {
  // Object frame in, object frame out. Positions, unit normals and radius (= the spacing used), and the
  // colours of the input when it has them (each sample the colour of the input point it came from);
  // colours never change the geometry.
  // Never empty for non-empty input: when the fit fails (ok = false) this is the Poisson-disk resampling
  // of the input points themselves, so the result is never worse than the points it came from.
  PointCloud surface;
  bool ok = false;            // true: `surface` is the fitted mean surface
  std::string reason;         // why the fit was rejected (empty when ok)
  double coverage = 0.0;      // fraction of (resampled) input points within coverage_distance of `surface`; higher is better
  std::size_t active_voxels = 0;  // voxels of the signed distance field
  float spacing = 0.f;        // Poisson-disk radius actually used (>= params.spacing when capped)
};

// Throws InvalidArgument for an empty cloud, missing, zero or non-finite normals (others are normalised), non-finite
// positions, or non-positive / non-finite parameters. Deterministic for (points, params) on any thread count.
SurfaceResult fitSurface(const PointCloud& oriented_points, const SurfaceParams& params = {});

}  // namespace rescan::vdb
