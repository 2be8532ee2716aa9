#pragma once
// Pose proposal (Rescan section 3.3; docs/propose.md): for every dynamic object of the temporal model, a
// ranked list of candidate poses in a new scan. Dense search over a 0.10 m x-z grid x yaw steps, scored
// coarse to fine on the object's 8, 4, 2 cm Poisson levels with real rejection, non-maximum suppression,
// the object's past poses always added, gravity-constrained point-to-plane ICP refinement, a final 1 cm
// re-score and NMS again. The scoring and ICP kernels run on Vulkan (ctx) or their CPU reference (nullptr);
// both give the same answers within the kernels' stated tolerance.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "engine/core/model.h"
#include "engine/core/point_cloud.h"
#include "engine/core/proposal.h"
#include "kernels/propose/icp_step.h"
#include "kernels/propose/score_poses.h"
#include "vdb/propose/build_nearest_field.h"

namespace rescan::gpu {
class Context;
}

namespace rescan::propose {

struct ProposeParams {
  float grid_step = 0.10f;        // metres: x-z translation grid spacing over the scan bounds
  int grid_margin = 1;            // cells added beyond the scan bounds on each side
  int yaw_steps = 10;             // yaw samples over 360 degrees (10: 36 degree steps)
  // Score thresholds for the 8, 4 and 2 cm levels: a pose scoring <= threshold is dropped.
  float keep_8cm = 0.25f;
  float keep_4cm = 0.35f;
  float keep_2cm = 0.40f;
  // Before the 8 cm level, objects whose 8 cm level has at least coarse_min_points points are scored on a
  // 16 cm Poisson-disk subset of it, dropping poses at or below keep_16cm (keep_best and keep_floor as
  // for the other levels): most of the grid lies where nothing of the object could be, and a 16 cm cloud
  // has a quarter of the points to say so. 0 points: never.
  std::size_t coarse_min_points = 32;
  float keep_16cm = 0.15f;
  // ... except the best keep_best poses of each level scoring above keep_floor: an object the scan shows
  // only in part (a sofa seen from one side: a fifth of its model) scores under the thresholds even where it
  // stands, and would otherwise get no candidate there at all.
  std::size_t keep_best = 64;
  float keep_floor = 0.10f;
  double nms_distance = 0.20;     // metres: a pose whose posed centroid is this close to a better one is dropped
  double nms_overlap = 0.50;      // fraction: ... or whose voxel overlap with a better one exceeds this
  float nms_voxel = 0.05f;        // metres: voxel side for the overlap (occupied voxels of the 8 cm level)
  std::size_t max_refine = 48;    // per object: NMS survivors passed to ICP (best first)
  std::size_t max_candidates = 32;  // per object in the result (past poses always included)
  bool icp_everywhere = false;    // also run ICP at every grid pose before the coarse pass (paper 3.3)
  int everywhere_iterations = 3;  // ICP steps per grid pose when icp_everywhere (8 cm level)
  kernels::IcpRefineParams icp{};   // refinement of the survivors (2 cm level); 10 steps, 0.10 m, 60 degrees
  kernels::ScoreParams score{};     // pose score (docs/propose.md "Kernels"; point distance or point-to-plane)
  vdb::NearestFieldParams field{};  // scan lookup: 0.02 m voxels, 0.10 m band
  std::uint64_t seed = 0;           // Poisson levels of the objects
};

struct StageStats {
  std::string stage;           // "grid", "icp_everywhere", "score_16cm" (when used), "score_8cm", "score_4cm",
                               // "score_2cm", "nms", "history", "icp", "rescore_1cm", "final"
  std::size_t poses_in = 0;    // poses entering the stage
  std::size_t poses_out = 0;   // poses leaving it (survivors)
  std::size_t points = 0;      // object points per pose at this stage (0 where not applicable)
  double seconds = 0.0;        // wall time
};

struct ObjectStats {
  std::int32_t uid = 0;
  std::int32_t class_id = 0;
  std::vector<StageStats> stages;  // in pipeline order
  double seconds = 0.0;
};

struct ProposeResult {
  ProposalSet proposals;            // one entry per dynamic object, sorted by uid
  std::vector<ObjectStats> objects; // same order
  std::size_t poses_scored = 0;     // (pose, level) evaluations over every object and level
  std::size_t point_pose_evaluations = 0;  // sum of poses x object points over every score and ICP call
  double field_seconds = 0.0;       // building and uploading the scan's NearestField
  // The scan's NearestField (scan frame, params.field), kept so later stages can score further poses
  // against the same scan (engine/arrange/carry.h) without building it again.
  std::shared_ptr<const NearestField> field;
  double seconds = 0.0;             // whole stage, wall time
  std::string device;               // "cpu" or the Vulkan device name
};

// Proposals for every dynamic object (model.isStatic false) of `model` in `scan` (scan frame, metres).
// Missing normals (scan or object geometry) are estimated (engine/points/normals.h). y of every pose is
// the object's height in its latest placement (0 without one); the latest placements of every past
// arrangement are added as from_history candidates. Deterministic for (model, scan, params) on any thread
// count and (within the kernels' tolerance) on either implementation. Throws InvalidArgument for bad
// parameters, an empty or non-finite scan, or an invalid model; GpuError from Vulkan.
ProposeResult proposePoses(const TemporalModel& model, const PointCloud& scan, gpu::Context* ctx,
                           const ProposeParams& params = {});

// Non-maximum suppression over candidates sorted best first: keeps a candidate unless a kept one has its
// posed centroid within `distance` metres or a voxel overlap (|A n B| / min(|A|, |B|), `voxel` metres)
// above `overlap`. Candidates with from_history are never dropped (they still suppress later ones).
// Stops after `max_keep` kept candidates. `object` is the object's cloud used for the overlap (object frame).
std::vector<PoseCandidate> suppressNonMaxima(const std::vector<PoseCandidate>& sorted, const PointCloud& object,
                                             double distance, double overlap, float voxel, std::size_t max_keep);

}  // namespace rescan::propose
