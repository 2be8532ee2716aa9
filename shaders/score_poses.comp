#version 450
// Pose score (Rescan section 3.3; kernels/propose/score_poses.h): for one pose per invocation, the sum
// over object points of weight_normal exp(-theta^2 / (2 sigma_normal^2)) + weight_dist exp(-d^2 /
// (2 sigma_dist^2)) (defaults 0.05, 0.5 rad, 0.95, 0.10 m) for the nearest scan point within max_dist
// with normals within the cone (else 0), in fixed point (1/65536) so that the sum is exact and
// independent of the order of the additions. CPU reference: kernels/propose/score_poses_cpu.cpp.
#extension GL_GOOGLE_include_directive : require
#include "score_poses_layout.h"

layout(local_size_x = SCORE_WORKGROUP) in;

// The field: block_table, leaf_voxels, scan and fieldLookup.
#include "nearest_field_lookup.h"

layout(std430, binding = SCORE_BINDING_OBJECT) readonly buffer ObjectPoints { PointNormal object[]; };
layout(std430, binding = SCORE_BINDING_POSES) readonly buffer Poses { PoseRows poses[]; };
layout(std430, binding = SCORE_BINDING_OUT) writeonly buffer Out { uint out_sum[]; };

layout(push_constant) uniform Push { ScorePush pc; };

void main() {
  // One invocation per pose: the object points are read in the same order by every invocation of a
  // subgroup (coherent loads), and the pose's sum is one integer accumulator (exact, order-free).
  uint pose = gl_GlobalInvocationID.x + gl_WorkGroupID.y * pc.groups_x * SCORE_WORKGROUP;
  if (pose >= pc.pose_count) return;
  PoseRows P = poses[pose];
  float max_d2 = pc.params0.x * pc.params0.x;
  uint acc = 0u;
  for (uint i = 0u; i < pc.point_count; ++i) {
    vec3 o = object[i].p.xyz;
    vec3 on = object[i].n.xyz;
    vec3 p = vec3(dot(P.r0.xyz, o) + P.r0.w, dot(P.r1.xyz, o) + P.r1.w, dot(P.r2.xyz, o) + P.r2.w);
    int q = fieldLookup(pc.field, p);
    if (q < 0) continue;
    vec3 qp = scan[q].p.xyz;
    vec3 qn = scan[q].n.xyz;
    vec3 dv = p - qp;
    float d2 = dot(dv, dv);
    if (d2 > max_d2) continue;
    vec3 n = vec3(dot(P.r0.xyz, on), dot(P.r1.xyz, on), dot(P.r2.xyz, on));
    float c = dot(n, qn);
    if (pc.params1.w > 0.5) c = abs(c);  // normals compared up to sign
    if (c < pc.params0.y) continue;
    float theta = acos(clamp(c, -1.0, 1.0));
    float dd = pc.params1.z > 0.5 ? abs(dot(qn, dv)) : sqrt(d2);
    float s = pc.params1.x * exp(-theta * theta * pc.params0.w) + pc.params1.y * exp(-dd * dd * pc.params0.z);
    acc += uint(clamp(s, 0.0, 1.0) * SCORE_FIXED_SCALE + 0.5);
  }
  out_sum[pose] = acc;
}
