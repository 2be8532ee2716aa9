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

layout(binding = SCORE_BINDING_OBJECT) uniform samplerBuffer object;  // PointNormal: texel 2i position, 2i + 1 normal
layout(std430, binding = SCORE_BINDING_POSES) readonly buffer Poses { PoseRows poses[]; };
layout(std430, binding = SCORE_BINDING_OUT) writeonly buffer Out { uint out_sum[]; };

layout(push_constant) uniform Push { ScorePush pc; };

// Object point i at pose P (p, n), then the field's point index q for p (-1: none) and its scan point
// qp with normal qn (scan point 0 where q < 0, discarded by pointScore), in steps.
struct Gathered {
  vec3 p, n, qp, qn;
  int q;
};
Gathered posePoint(PoseRows P, int i) {
  Gathered g;
  vec3 o = texelFetch(object, 2 * i).xyz;
  vec3 on = texelFetch(object, 2 * i + 1).xyz;
  g.p = vec3(dot(P.r0.xyz, o) + P.r0.w, dot(P.r1.xyz, o) + P.r1.w, dot(P.r2.xyz, o) + P.r2.w);
  g.n = vec3(dot(P.r0.xyz, on), dot(P.r1.xyz, on), dot(P.r2.xyz, on));
  return g;
}
void fetchScan(inout Gathered g) {
  int qs = max(g.q, 0);
  g.qp = scanPoint(qs);
  g.qn = scanNormal(qs);
}

// The point's score in 1/SCORE_FIXED_SCALE units (0 without a correspondence), the CPU reference's arithmetic.
uint pointScore(Gathered g, float max_d2) {
  vec3 dv = g.p - g.qp;
  float d2 = dot(dv, dv);
  float c = dot(g.n, g.qn);
  if (pc.params1.w > 0.5) c = abs(c);  // normals compared up to sign
  uint r = 0u;
  if (g.q >= 0 && !(d2 > max_d2) && !(c < pc.params0.y)) {
    float theta = acos(clamp(c, -1.0, 1.0));
    float dd = pc.params1.z > 0.5 ? abs(dot(g.qn, dv)) : sqrt(d2);
    float s = pc.params1.x * exp(-theta * theta * pc.params0.w) + pc.params1.y * exp(-dd * dd * pc.params0.z);
    r = uint(clamp(s, 0.0, 1.0) * SCORE_FIXED_SCALE + 0.5);
  }
  return r;
}

// Points whose loads are issued together (4 and 16 measured no faster on lavapipe, docs/propose.md).
#define SCORE_BATCH 8

void main() {
  // One invocation per pose: the object points are read in the same order by every invocation of a
  // subgroup, and the pose's sum is one integer accumulator (exact, order-free).
  uint pose = gl_GlobalInvocationID.x + gl_WorkGroupID.y * pc.groups_x * SCORE_WORKGROUP;
  if (pose >= pc.pose_count) return;
  PoseRows P = poses[pose];
  float max_d2 = pc.params0.x * pc.params0.x;
  uint acc = 0u;
  int n = int(pc.point_count);
  // SCORE_BATCH points at a time, each step of the lookup for all of them before the next step: the
  // gathers of one step are independent and overlap, where one point's chain (block, voxel, scan point)
  // would wait on each in turn. The loads are unconditional: llvmpipe runs the lanes of a SIMD group
  // through every branch anyway (docs/propose.md, "Kernels").
  int i = 0;
  for (; i + SCORE_BATCH <= n; i += SCORE_BATCH) {
    Gathered g[SCORE_BATCH];
    FieldCell c[SCORE_BATCH];
    int l[SCORE_BATCH];
    for (int k = 0; k < SCORE_BATCH; ++k) g[k] = posePoint(P, i + k);
    for (int k = 0; k < SCORE_BATCH; ++k) c[k] = fieldCell(pc.field, g[k].p);
    for (int k = 0; k < SCORE_BATCH; ++k) l[k] = fieldLeaf(c[k]);
    for (int k = 0; k < SCORE_BATCH; ++k) g[k].q = fieldVoxel(c[k], l[k]);
    for (int k = 0; k < SCORE_BATCH; ++k) fetchScan(g[k]);
    for (int k = 0; k < SCORE_BATCH; ++k) acc += pointScore(g[k], max_d2);
  }
  for (; i < n; ++i) {
    Gathered g = posePoint(P, i);
    g.q = fieldLookup(pc.field, g.p);
    fetchScan(g);
    acc += pointScore(g, max_d2);
  }
  out_sum[pose] = acc;
}
