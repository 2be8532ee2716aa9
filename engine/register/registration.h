#pragma once
// Registration of a later scan to the temporal model's frame (docs/stages.md, "Registration"): a real
// capture is turned and shifted against the first scan; the stages after it assume the model's frame
// (Y up, metres, the first scan's floor and walls where they were).
//
//   1. gravity: the scan's RANSAC floor (engine/arrange/static_structure.h) turned to +Y, its height moved
//      to the floor of the model's static structure (floors and walls found on sample_radius Poisson-disk
//      subsets of the scan and of the model's structure);
//   2. candidates: every yaw that turns a scan wall normal onto a model wall normal (either sign, so 90 and
//      180 degree symmetric rooms give all their look-alike yaws), and per yaw the floor translations that
//      put parallel walls onto each other (pairs of non-parallel wall constraints, single constraints, none),
//      plus the identity;
//   3. scoring: the scan's static points (a Poisson-disk subset) against a NearestField of the model's
//      static structure (4 cm voxels, RegisterParams::field), with the pose-scoring kernel of the proposals (kernels/propose/score_poses.h):
//      moved furniture is never part of it, and a scan point the model never saw only scores 0; first on
//      a sample 4 x sample_radius apart, the best `prefilter` again on one 2 x sample_radius apart;
//   4. refinement: the best candidates refined by the gravity-constrained ICP (kernels/propose/icp_step.h)
//      with the vertical offset free, scored again; static scores within `tie_margin` of the best (a
//      symmetric room) are told apart by every scan point against the whole model (objects at their latest
//      placements), so the furniture that did not move fixes the yaw. Only when one of them is another pose
//      than the best (apart by apply_translation or apply_rotation_deg): refined candidates that converged
//      on one pose need no telling apart.
// A correction within the registration's own noise (both below `apply_translation` and `apply_rotation_deg`)
// is not applied: a scan already in the model's frame is left exactly as it is.
//
// Deterministic for (model, scan, params) on any thread count (RANSAC from a seed, fixed subsets, the
// kernels' fixed-order sums).
#include <cstddef>
#include <cstdint>
#include <string>

#include "engine/arrange/static_structure.h"
#include "engine/core/math.h"
#include "engine/core/model.h"
#include "engine/core/point_cloud.h"
#include "kernels/propose/icp_step.h"
#include "kernels/propose/score_poses.h"
#include "vdb/propose/build_nearest_field.h"

namespace rescan::gpu {
class Context;
}

namespace rescan::registration {

struct RegisterParams {
  bool enabled = true;                 // false: the scan is taken as already in the model's frame
  float sample_radius = 0.05f;         // metres: Poisson-disk radius of the scan points that are scored
  double wall_parallel_deg = 5.0;      // degrees: wall normals closer than this (either sign) are parallel
  double min_constraint_angle_deg = 30.0;  // degrees: two wall constraints fix a translation when this far apart
  double max_translation = 10.0;       // metres on the floor: candidates farther from the origin are dropped
  double max_tilt_deg = 30.0;          // degrees: a scan floor tilted more than this is refused (not a floor)
  // Candidates are scored on the scan's static points at 4 x sample_radius (only when there are more than
  // `prefilter` of them; 0: never), the best `prefilter` again at 2 x sample_radius, and the best `refine`
  // of those refined by ICP.
  std::size_t prefilter = 256;
  std::size_t refine = 8;
  double tie_margin = 0.05;            // static scores within this of the best are compared on every point
  double min_score = 0.5;              // best static score below this: the scan cannot be registered
  // Not applied below both (see the header comment). Registering an aligned tiny-preset scan finds about
  // 1 mm and 0.01 degree (RANSAC planes on 2 cm points, the ICP's convergence); 1 cm is a third of the
  // step's unmoved distance, so a smaller correction is noise, not a motion; 0.5 degree is 1.7 cm at 2 m.
  double apply_translation = 0.01;     // metres (3D)
  double apply_rotation_deg = 0.5;     // degrees (tilt and yaw together)
  kernels::ScoreParams score;          // the proposals' pose score (10 cm correspondences)
  kernels::IcpRefineParams icp = [] {  // gravity-constrained ICP, the vertical offset free
    kernels::IcpRefineParams p;
    p.iterations = 20;
    p.solve.solve_y = true;
    p.solve.rotation_scale = 0.0;      // the sample's x-z radius (the room's)
    return p;
  }();
  // The model's lookup: 4 cm voxels, 10 cm band. Coarser than the proposals' 2 cm: the scored points are
  // 5 and 10 cm apart and the score's sigma is 10 cm, and the ICP's point-to-plane residuals do not depend
  // on which point of a wall a voxel holds; turned and shifted cluttered-preset scans are found to 1 mm and
  // 0.02 degree as at 2 cm, for a quarter of the build (the field was 2.4 of the 2.7 s of an aligned
  // cluttered scan at 2 cm; bench/bench_register.cpp).
  vdb::NearestFieldParams field = {.voxel = 0.04f, .band = 0.10f};
};

// Seconds of registerScan's phases (bench/bench_register.cpp prints them; the debug log names them).
struct RegistrationTimes {
  double model_structure = 0.0;  // the model's placed static geometry, its subset, floor and walls
  double scan_structure = 0.0;   // the scan's subset, floor and walls
  double static_field = 0.0;     // the NearestField of the model's static structure
  double score = 0.0;            // scoring the candidates on the coarse subset
  double refine = 0.0;           // ICP of the best candidates and their fine scores
  double tie_break = 0.0;        // the whole model's field and every scan point on the tied poses
};

struct Registration {
  bool applied = false;        // the scan was moved by `pose`; false: left as it is (pose is the identity)
  Pose pose;                   // scan frame -> model frame (identity when not applied)
  Pose found;                  // what the registration found, applied or not
  double yaw_deg = 0.0;        // of `found` about +Y, degrees in (-180, 180]
  double tilt_deg = 0.0;       // of the scan's floor against +Y, degrees (corrected by `found`)
  Vec3d translation = Vec3d::Zero();  // of `found`, metres
  double static_score = 0.0;   // the scan's static points explained by the model's structure, [0, 1]
  double full_score = 0.0;     // every scan point against the whole model, [0, 1]
  std::size_t candidates = 0;  // poses scored
  std::size_t scan_walls = 0, model_walls = 0;
  double seconds = 0.0;
  RegistrationTimes times;
};

// Registers `scan` (positions; normals used when present, estimated otherwise) to the static structure
// of `model`'s latest arrangement. ctx: the kernels' Vulkan context (nullptr: CPU reference). `statics`:
// the floor and wall finder run on the scan and on the model's structure (the step's; its oracle is never
// used here: labels are not read), its seed also that of the scored subsets.
// Throws IoError starting with `scan_name` when the scan cannot be registered (no floor in the scan or the
// model, no static structure, or no candidate explaining at least min_score of the scan's structure);
// InvalidArgument for a model without arrangements or an empty scan; GpuError from the kernels.
Registration registerScan(const TemporalModel& model, const PointCloud& scan, gpu::Context* ctx,
                          const std::string& scan_name, const RegisterParams& params = {},
                          const arrange::StaticParams& statics = {});

// The model's static objects at their latest placements, one cloud (model frame, with normals when the
// geometry has them); `all` = every object.
PointCloud placedGeometry(const TemporalModel& model, bool all);

}  // namespace rescan::registration
