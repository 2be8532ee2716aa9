// score_poses.comp <-> kernels/propose/score_poses_gpu.cpp (Rescan section 3.3 pose score, BRIEF section 4).
// Bindings: 0 block_table int[], 1 leaf_voxels int[], 2 scan PointNormal[], 3 object PointNormal[],
//           4 poses PoseRows[], 5 out uint[] (per pose: sum of per-point scores in 1/65536 units).
// One invocation per pose (SCORE_WORKGROUP poses per workgroup); invocation (x, y) scores pose
// gl_GlobalInvocationID.x + gl_WorkGroupID.y * groups_x * SCORE_WORKGROUP.
#ifndef RESCAN_SCORE_POSES_LAYOUT_H
#define RESCAN_SCORE_POSES_LAYOUT_H
#include "nearest_field_layout.h"

#define SCORE_WORKGROUP 64
#define SCORE_FIXED_SCALE 65536.0
#define SCORE_MAX_POINTS 65535

#ifdef __cplusplus
namespace rescan::shaders {
#endif

struct ScorePush {
  FieldHeader field;
  vec4 params0;  // max_dist (m), cos(max normal angle), 1/(2 sigma_d^2), 1/(2 sigma_theta^2)
  vec4 params1;  // weight_normal, weight_dist, variant (0 point distance, 1 point-to-plane), unsigned normals (0/1)
  uint pose_count;
  uint point_count;
  uint groups_x;
  uint pad;
};

#ifdef __cplusplus
}  // namespace rescan::shaders
static_assert(sizeof(rescan::shaders::ScorePush) == 80);
#endif
#endif
