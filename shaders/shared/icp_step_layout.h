// icp_step.comp <-> kernels/propose/icp_step_gpu.cpp (gravity-constrained point-to-plane ICP,
// kernels/propose/icp_step.h, engine/core/icp_system.h).
// Bindings: the field's three (nearest_field_layout.h), then the ICP_BINDING_* below.
// One invocation per pose (ICP_WORKGROUP poses per workgroup), pose = gl_GlobalInvocationID.x +
// gl_WorkGroupID.y * groups_x * ICP_WORKGROUP; the 16 numbers of rescan::IcpSystem are summed in point
// order (deterministic).
#ifndef RESCAN_ICP_STEP_LAYOUT_H
#define RESCAN_ICP_STEP_LAYOUT_H
#include "glsl_shim.h"
#include "nearest_field_layout.h"

#define ICP_BINDING_OBJECT 3  // PointNormal[] as a texel buffer (FIELD_TEXEL_FORMAT_VEC4): the object's points (object frame)
#define ICP_BINDING_POSES 4   // PoseRows[]: one per pose, with its pivot
#define ICP_BINDING_OUT 5     // IcpPartial[]: one per pose
#define ICP_BINDING_COUNT 6

#define ICP_WORKGROUP 64
#define ICP_MAX_POINTS 16777216  // 2^24: the float sums of IcpPartial stay exact counts up to here

RESCAN_SHARED_BEGIN

struct IcpPush {
  FieldHeader field;
  vec4 params0;  // max correspondence distance (m), cos(max normal angle), unsigned normals (0/1), spare
  uint pose_count;
  uint point_count;
  uint groups_x;
  uint pad;
};

// rescan::IcpSystem::v in float: v[0..9] upper triangle of J^T J, v[10..13] -J^T r, v[14] weight,
// v[15] sum of r^2; a[i] holds v[4i..4i+3].
struct IcpPartial {
  vec4 a[4];
};

RESCAN_SHARED_END

#ifdef __cplusplus
static_assert(sizeof(rescan::shaders::IcpPush) == 64);
static_assert(sizeof(rescan::shaders::IcpPartial) == 64);
static_assert(ICP_BINDING_OBJECT == FIELD_BINDING_FIRST_FREE);
#endif
#endif
