#pragma once
// The four terms of the arrangement objective (Rescan section 3.4; docs/arrangement.md "Terms"),
// each in [0, 1], higher is better, and their weighted mean. Closed forms only; the voxel work lives in
// vdb/arrange/occupancy.h and the incremental bookkeeping in arrangement.cpp.
#include <cstddef>

#include "engine/core/math.h"
#include "engine/core/point_cloud.h"

namespace rescan::arrange {

struct Weights {
  double coverage = 2.0;      // the paper's set {2.0, 0.3, 1.0, 1.8} is the default
  double geometry = 0.3;
  double intersection = 1.0;
  double hysteresis = 1.8;
  static Weights paper() { return {2.0, 0.3, 1.0, 1.8}; }
  // The reference's annealing weights (it greedy-starts with the paper's set).
  static Weights referenceAnnealing() { return {1.8, 0.5, 1.0, 3.0}; }
};

// Per-term switches (the paper's ablation table): a disabled term leaves the weighted mean.
struct TermSwitches {
  bool coverage = true, geometry = true, intersection = true, hysteresis = true;
};

struct Terms {
  double coverage = 0.0;      // fraction of dynamic scan voxels covered by a placed object's surface voxel
  double geometry = 0.0;      // mean proposal score of the placed objects (0 with none)
  double intersection = 1.0;  // 1 - worst pairwise interpenetration (1 with fewer than two objects)
  double hysteresis = 0.0;    // mean hysteresis score of the placed objects (0 with none)
};

enum class HysteresisVariant {
  kFixedWidth,  // h + (1 - h) exp(-|dt|^2 / (2 sigma^2)), sigma fixed in metres (default)
  kReference,   // the reference's: width sigma = reference_k / (object diagonal), so a ~1 m chair gets ~7 m
};

struct HysteresisParams {
  double novel = 0.4;   // score of an object never placed before (paper: 0.4)
  double h = 0.4;       // lowest score of an existing object, reached far from its previous pose (paper: h)
  double sigma = 0.5;   // metres, fixed width: 0.5 m of motion keeps 0.4 + 0.6 e^-0.5 = 0.76, 1.5 m gives 0.41
  HysteresisVariant variant = HysteresisVariant::kFixedWidth;
  double reference_k = 7.0;  // m^2, kReference only: sigma = reference_k / diagonal
  // Score of an object of the previous arrangement that the new one leaves out; < 0: such objects are not
  // counted (the paper's mean over placed objects). At h, "moved far" and "gone" cost the same
  // (docs/arrangement.md, "Terms").
  double absent = -1.0;
};

enum class IntersectionVariant {
  kVoxelOverlap,  // solid voxels in both / solid voxels of the smaller object (default)
  kMahalanobis,   // the paper's: exp(-SD_M^2 / (2 sigma^2)) of the centroid covariances
};

struct IntersectionParams {
  IntersectionVariant variant = IntersectionVariant::kVoxelOverlap;
  double mahalanobis_sigma = 1.0;       // kMahalanobis: width in Mahalanobis units (dimensionless)
  double covariance_floor = 1e-4;       // m^2 added to every covariance's diagonal (flat objects), kMahalanobis
};

// Hysteresis of one placed object: `novel` when it has no previous pose, otherwise
// h + (1 - h) exp(-|now - before|^2 / (2 sigma^2)) with sigma fixed (kFixedWidth) or
// reference_k / diagonal (kReference; diagonal = the object's bounding-box diagonal, metres, > 0).
// Centroids in metres, scan frame. Throws InvalidArgument for sigma <= 0, h or novel outside [0, 1].
double hysteresisScore(const Vec3d& now, const Vec3d* before, double diagonal, const HysteresisParams& params);

// Interpenetration of two solids from voxel counts: overlap / min(count_a, count_b) in [0, 1]; 0 when either
// is empty. Two unit cubes overlapping by half: 0.5.
double overlapFraction(std::size_t overlap, std::size_t count_a, std::size_t count_b);

// How far solid A reaches into solid B, with a one-voxel contact tolerance (what kVoxelOverlap uses):
// |E(A) and B| / |E(A)|, E the one-voxel erosion, so objects that merely touch (a lamp on a night stand, a
// chair against a table: one shared voxel layer) do not interpenetrate; an A too thin to have an interior
// (E(A) empty) uses |A and E(B)| / |A|, how much of it lies inside B's interior. The pair's value is the
// larger of A into B and B into A. Two unit cubes overlapping by half: 0.5 either way.
double interpenetration(std::size_t eroded_a_in_b, std::size_t eroded_a, std::size_t a_in_eroded_b, std::size_t a);

// Centroid and covariance of an object's geometry in its own frame (metres, m^2). Empty geometry: zeros.
struct ShapeStats {
  Vec3d centroid = Vec3d::Zero();
  Mat3d covariance = Mat3d::Zero();
  double diagonal = 0.0;  // bounding-box diagonal, metres
};
ShapeStats shapeStats(const PointCloud& geometry);

// The paper's symmetric Mahalanobis interpenetration of two posed objects, in [0, 1]:
// SD = 0.5 (D_M(m, T_a c_a, R_a S_a R_a^T) + D_M(m, T_b c_b, R_b S_b R_b^T)), m the midpoint of the two
// centroids, value exp(-SD^2 / (2 sigma^2)). Coincident centroids give 1.
double mahalanobisOverlap(const ShapeStats& a, const Pose& pa, const ShapeStats& b, const Pose& pb,
                          const IntersectionParams& params);

// Weighted mean of the enabled terms. Throws InvalidArgument for a negative or non-finite weight, or when
// the enabled weights sum to zero.
double combineTerms(const Terms& terms, const Weights& weights, const TermSwitches& enabled);

}  // namespace rescan::arrange
