// icp_step.comp <-> kernels/propose/icp_step_gpu.cpp (gravity-constrained point-to-plane ICP, engine/core/icp_system.h).
// Bindings: 0 block_table int[], 1 leaf_voxels int[], 2 scan PointNormal[], 3 object PointNormal[],
//           4 poses PoseRows[] (with pivot), 5 out IcpPartial[] (one per pose).
// One invocation per pose (ICP_WORKGROUP poses per workgroup), pose = gl_GlobalInvocationID.x +
// gl_WorkGroupID.y * groups_x * ICP_WORKGROUP; the 16 numbers of rescan::IcpSystem are summed in point
// order (deterministic).
#ifndef RESCAN_ICP_STEP_LAYOUT_H
#define RESCAN_ICP_STEP_LAYOUT_H
#include "nearest_field_layout.h"

#define ICP_WORKGROUP 64

#ifdef __cplusplus
namespace rescan::shaders {
#endif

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

#ifdef __cplusplus
}  // namespace rescan::shaders
static_assert(sizeof(rescan::shaders::IcpPush) == 64);
static_assert(sizeof(rescan::shaders::IcpPartial) == 64);
#endif
#endif
