#version 450
// One gravity-constrained point-to-plane ICP step at many poses at once (Rescan section 3.3): per pose,
// the 16 numbers of rescan::IcpSystem (engine/core/icp_system.h) over correspondences (posed object point
// -> field's nearest scan point within max_dist, normals within the cone). Sums in point
// order (one invocation per pose): the same result on every run. The host solves
// (solveIcpStep). CPU reference: kernels/propose/icp_step_cpu.cpp.
#extension GL_GOOGLE_include_directive : require
#include "icp_step_layout.h"

layout(local_size_x = ICP_WORKGROUP) in;

// The field: block_table, leaf_voxels, scan and fieldLookup.
#include "nearest_field_lookup.h"

layout(std430, binding = ICP_BINDING_OBJECT) readonly buffer ObjectPoints { PointNormal object[]; };
layout(std430, binding = ICP_BINDING_POSES) readonly buffer Poses { PoseRows poses[]; };
layout(std430, binding = ICP_BINDING_OUT) writeonly buffer Out { IcpPartial out_sys[]; };

layout(push_constant) uniform Push { IcpPush pc; };

void main() {
  // One invocation per pose, points in order: a fixed summation order, so the same result on every run.
  uint pose = gl_GlobalInvocationID.x + gl_WorkGroupID.y * pc.groups_x * ICP_WORKGROUP;
  if (pose >= pc.pose_count) return;
  float v[16];
  for (int k = 0; k < 16; ++k) v[k] = 0.0;
  PoseRows P = poses[pose];
  vec3 pivot = P.pivot.xyz;
  float max_d2 = pc.params0.x * pc.params0.x;
  for (uint i = 0u; i < pc.point_count; ++i) {
    vec3 o = object[i].p.xyz;
    vec3 p = vec3(dot(P.r0.xyz, o) + P.r0.w, dot(P.r1.xyz, o) + P.r1.w, dot(P.r2.xyz, o) + P.r2.w);
    int qi = fieldLookup(pc.field, p);
    if (qi < 0) continue;
    vec3 q = scan[qi].p.xyz;
    vec3 n = scan[qi].n.xyz;
    vec3 dv = p - q;
    if (dot(dv, dv) > max_d2) continue;
    vec3 on = object[i].n.xyz;
    vec3 n0 = vec3(dot(P.r0.xyz, on), dot(P.r1.xyz, on), dot(P.r2.xyz, on));
    float cn = dot(n0, n);
    if (pc.params0.z > 0.5) cn = abs(cn);  // normals compared up to sign
    if (cn < pc.params0.y) continue;
    vec3 d = p - pivot;
    float j0 = n.x, j1 = n.z, j2 = n.x * d.z - n.z * d.x, j3 = n.y;
    float r = dot(n, dv);
    v[0] += j0 * j0; v[1] += j0 * j1; v[2] += j0 * j2; v[3] += j0 * j3;
    v[4] += j1 * j1; v[5] += j1 * j2; v[6] += j1 * j3;
    v[7] += j2 * j2; v[8] += j2 * j3;
    v[9] += j3 * j3;
    v[10] -= j0 * r; v[11] -= j1 * r; v[12] -= j2 * r; v[13] -= j3 * r;
    v[14] += 1.0;
    v[15] += r * r;
  }
  for (int a = 0; a < 4; ++a) out_sys[pose].a[a] = vec4(v[4 * a], v[4 * a + 1], v[4 * a + 2], v[4 * a + 3]);
}
