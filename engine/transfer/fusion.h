#pragma once
// Geometry fusion of one object (Rescan section 3.6; docs/transfer.md): the object's new scan segment is
// aligned to its model by gravity-constrained point-to-plane ICP (correspondences within 5 cm and 10
// degrees, the shared solveIcpStep with its degenerate-system guard), merged with the model, and a mean
// surface fitted through it (vdb::fitSurface) and resampled uniformly with normals. A failed fit falls
// back to the merged points resampled, so the result is never empty nor worse than its inputs.
#include <cstdint>
#include <string>

#include "engine/core/icp_system.h"
#include "engine/core/point_cloud.h"
#include "vdb/transfer/surface.h"

namespace rescan::transfer {

struct FusionParams {
  float icp_max_dist = 0.05f;                  // metres: correspondence distance (reference: 0.05)
  float icp_max_angle = 0.17453293f;           // radians (10 degrees): correspondence normal angle
  int icp_iterations = 20;                     // at most this many ICP steps
  double icp_converged = 1e-4;                 // metres (and radians): a step smaller than this stops ICP
  double max_correction_translation = 0.10;    // metres: a total ICP correction beyond this is refused (no drift)
  double max_correction_rotation = 0.2618;     // radians (15 degrees): likewise
  IcpSolveParams solve{};                      // step guard (rotation_scale is set to the object radius)
  std::size_t min_segment_points = 30;         // a smaller segment is not merged (geometry only resampled)
  // When ICP is refused, the segment is merged at the given pose only if at least this fraction of its
  // points has a correspondence there (it lies on the model); otherwise it is left out, so a wrong
  // segment cannot double the model's surface.
  double min_merge_inliers = 0.2;
  vdb::SurfaceParams surface{};                // mean surface and resampling (spacing 1 cm, cap in max_points)
  // The scan's measured point spacing, metres (0: not known). A segment from a scan more than twice as
  // dense as surface.spacing is thinned to that spacing (Poisson disk) after the min_segment_points test
  // and before ICP and the merge: the model is resampled at that spacing anyway, and fusion's cost then
  // follows the object's area rather than the scan's density.
  float scan_spacing = 0.f;
};

struct FusionResult {
  PointCloud geometry;          // object frame: positions, unit normals, radius, and colours when model and segment both have them (never empty for a non-empty model or segment)
  Pose correction;              // object frame: aligned segment = correction * pose^-1 * segment (identity when ICP refused)
  Pose refined_pose;            // object -> scan after ICP: pose * correction^-1
  bool icp_ok = false;          // at least one accepted step and the total correction within limits
  std::string icp_reason;       // why ICP was refused or stopped early (empty when it converged)
  int icp_iterations = 0;       // accepted steps
  double icp_rms = 0.0;         // point-to-plane residual of the last step, metres
  double icp_inliers = 0.0;     // fraction of segment points with a correspondence after alignment
  bool merged = false;          // the segment entered the model (false: too small, or ICP refused and too few inliers)
  bool surface_ok = false;      // a mean surface was fitted (false: the merged points resampled)
  std::string surface_reason;
  double surface_coverage = 0.0;
  std::size_t points_before = 0, points_segment = 0, points_after = 0;
};

// `geometry`: the object's model, object frame (normals estimated when absent). `segment`: its scan
// points, scan frame (normals used when present). `pose`: object -> scan. Throws InvalidArgument when both
// are empty or a cloud has a non-finite point or inconsistent attributes. Deterministic on any thread count.
FusionResult fuseObject(const PointCloud& geometry, const PointCloud& segment, const Pose& pose, const FusionParams& params = {});

}  // namespace rescan::transfer
