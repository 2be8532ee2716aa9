#pragma once
// Static structure of a scan (Rescan section 3.4; docs/arrangement.md "Static structure"): the floor, the
// walls and a ceiling found by RANSAC on the scan's geometry alone (never its labels), and from them the
// dynamic mask the coverage term needs (scan points not explained by static structure).
//
// Floor: planes whose normal is within floor_max_angle_deg of +Y, inliers within inlier_distance; the plane
// with the most inliers wins. Walls: planes with a horizontal normal (they contain +Y), found one after
// another on the points left over. Ceiling: a horizontal plane at least ceiling_min_height above the floor.
// A plane's inliers count as static only in connected pieces (component_cell voxels, 26-neighbourhood) of
// at least min_component_points points, so a tabletop-sized patch coplanar with the floor or a wall never
// becomes structure. Walls must also span min_wall_height vertically (a sofa back or bed side does not).
// With normals present, an inlier's normal must also agree with the plane's (normal_agreement_deg).
//
// Deterministic for (scan, params): the RANSAC hypotheses come from Rng(seed) and are scored on a fixed
// subsample. Time O(points + iterations x sample_points).
#include <cstdint>
#include <vector>

#include "engine/core/class_table.h"
#include "engine/core/point_cloud.h"

namespace rescan::arrange {

struct StaticParams {
  float inlier_distance = 0.033f;      // metres, point-to-plane distance of an inlier (reference 3.3 cm)
  float floor_max_angle_deg = 37.f;    // degrees between a floor normal and +Y (reference ~37)
  float wall_max_tilt_deg = 10.f;      // degrees a wall normal may leave the horizontal plane
  float normal_agreement_deg = 40.f;   // degrees between a point normal and its plane's normal (both ways)
  int iterations = 400;                // RANSAC hypotheses per plane
  int sample_points = 40000;           // hypotheses are scored on at most this many points (fixed subsample)
  int max_walls = 12;                  // wall planes at most
  float component_cell = 0.05f;        // metres, voxel of the connected-component pass
  // Smallest connected piece of a plane kept as structure. 0 = from the cloud's density: min_component_area
  // divided by spacing^2, with the spacing estimated from nearest-neighbour distances; the reference's ~2000
  // points is this rule at its 1 cm clouds (0.2 m^2 / 1e-4 m^2), 500 at the tiny preset's 2 cm.
  std::size_t min_component_points = 0;
  float min_component_area = 0.2f;     // m^2, used when min_component_points == 0
  std::size_t min_component_floor = 50;// points, lower bound of the density rule (very sparse clouds)
  float min_wall_height = 1.0f;        // metres of vertical extent of a wall piece
  bool detect_ceiling = true;
  float ceiling_min_height = 1.9f;     // metres above the floor
  std::uint64_t seed = 1;              // RANSAC
  // ORACLE, for comparison only: take the mask from the scan's ground-truth class labels (oracle_classes)
  // instead of RANSAC. Off by default; StaticStructure::oracle_used records that it was used.
  bool oracle_from_labels = false;
  StaticClassSet oracle_classes = {1, 2, 22};  // wall, floor, ceiling (NYU40), when oracle_from_labels
};

struct Plane {
  Vec3d normal = Vec3d::UnitY();  // unit; floor and ceiling normals point up (+Y), walls horizontal
  double offset = 0.0;            // normal . x + offset = 0
  std::size_t inliers = 0;        // static points assigned to this plane
  double distance(const Vec3f& p) const { return normal.dot(p.cast<double>()) + offset; }
};

struct StaticStructure {
  std::vector<std::uint8_t> is_static;  // per scan point: 1 = floor, wall or ceiling (input order)
  bool has_floor = false;
  Plane floor;
  double floor_height = 0.0;            // y of the floor plane at x = z = 0, metres (0 without a floor)
  std::vector<Plane> walls;
  bool has_ceiling = false;
  Plane ceiling;
  std::size_t static_points = 0;
  std::size_t min_component_points = 0; // the value used (from the density rule when the param is 0)
  float spacing = 0.f;                  // estimated point spacing, metres (0 when not estimated)
  bool oracle_used = false;             // true: is_static came from ground-truth labels (comparison only)
};

// RANSAC static structure of `scan` (positions; normals used when present). Labels are never read unless
// params.oracle_from_labels. Throws InvalidArgument for non-finite points, or bad parameters (non-positive
// distances, angles outside (0, 90), iterations < 1). An empty scan gives an empty result.
StaticStructure detectStaticStructure(const PointCloud& scan, const StaticParams& params = {});

// ORACLE, for comparison only: is_static from the scan's ground-truth class labels (class in `classes`).
// InvalidArgument when the scan has no class labels. oracle_used is true; no planes.
StaticStructure oracleStaticMask(const PointCloud& scan, const StaticClassSet& classes);

// 1 where is_static is 0: the per-point dynamic mask that ArrangeInput::dynamic_mask takes.
std::vector<std::uint8_t> dynamicMask(const StaticStructure& s);

}  // namespace rescan::arrange
