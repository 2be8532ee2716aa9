// score_poses.comp <-> kernels/propose/score_poses_gpu.cpp: the pose score of kernels/propose/score_poses.h.
// Bindings: the field's three (nearest_field_layout.h), then the SCORE_BINDING_* below.
// One invocation per pose (SCORE_WORKGROUP poses per workgroup); invocation (x, y) scores pose
// gl_GlobalInvocationID.x + gl_WorkGroupID.y * groups_x * SCORE_WORKGROUP.
#ifndef RESCAN_SCORE_POSES_LAYOUT_H
#define RESCAN_SCORE_POSES_LAYOUT_H
#include "glsl_shim.h"
#include "nearest_field_layout.h"

#define SCORE_BINDING_OBJECT 3  // PointNormal[] as a texel buffer (FIELD_TEXEL_FORMAT_VEC4): the object's points (object frame)
#define SCORE_BINDING_POSES 4   // PoseRows[]: one per pose (pivot unused)
#define SCORE_BINDING_OUT 5     // uint[]: per pose, the sum of per-point scores in 1/SCORE_FIXED_SCALE units
#define SCORE_BINDING_COUNT 6

#define SCORE_WORKGROUP 64
#define SCORE_FIXED_SCALE 65536.0
#define SCORE_MAX_POINTS 65535

RESCAN_SHARED_BEGIN

struct ScorePush {
  FieldHeader field;
  vec4 params0;  // max_dist (m), cos(max normal angle), 1/(2 sigma_d^2), 1/(2 sigma_theta^2)
  vec4 params1;  // weight_normal, weight_dist, variant (0 point distance, 1 point-to-plane), unsigned normals (0/1)
  uint pose_count;
  uint point_count;
  uint groups_x;
  uint pad;
};

RESCAN_SHARED_END

#ifdef __cplusplus
static_assert(sizeof(rescan::shaders::ScorePush) == 80);
static_assert(SCORE_BINDING_OBJECT == FIELD_BINDING_FIRST_FREE);
#endif
#endif
