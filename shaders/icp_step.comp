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

layout(binding = ICP_BINDING_OBJECT) uniform samplerBuffer object;  // PointNormal: texel 2i position, 2i + 1 normal
layout(std430, binding = ICP_BINDING_POSES) readonly buffer Poses { PoseRows poses[]; };
layout(std430, binding = ICP_BINDING_OUT) writeonly buffer Out { IcpPartial out_sys[]; };

layout(push_constant) uniform Push { IcpPush pc; };

// Object point i at pose P (p, n0), then the field's point index qi for p (-1: none) and its scan point
// q with normal n (scan point 0 where qi < 0, discarded by addPoint), in steps.
struct Gathered {
  vec3 p, n0, q, n;
  int qi;
};
Gathered posePoint(PoseRows P, int i) {
  Gathered g;
  vec3 o = texelFetch(object, 2 * i).xyz;
  vec3 on = texelFetch(object, 2 * i + 1).xyz;
  g.p = vec3(dot(P.r0.xyz, o) + P.r0.w, dot(P.r1.xyz, o) + P.r1.w, dot(P.r2.xyz, o) + P.r2.w);
  g.n0 = vec3(dot(P.r0.xyz, on), dot(P.r1.xyz, on), dot(P.r2.xyz, on));
  return g;
}
void fetchScan(inout Gathered g) {
  int qs = max(g.qi, 0);
  g.q = scanPoint(qs);
  g.n = scanNormal(qs);
}

// Adds the point's correspondence, if it has one, to the system v (the CPU reference's tests).
void addPoint(Gathered g, vec3 pivot, float max_d2, inout float v[16]) {
  vec3 dv = g.p - g.q;
  float cn = dot(g.n0, g.n);
  if (pc.params0.z > 0.5) cn = abs(cn);  // normals compared up to sign
  if (g.qi < 0 || dot(dv, dv) > max_d2 || cn < pc.params0.y) return;
  vec3 n = g.n;
  vec3 d = g.p - pivot;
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

// Points whose loads are issued together (4 and 16 measured no faster on lavapipe, docs/propose.md).
#define ICP_BATCH 8

void main() {
  // One invocation per pose, points in order: a fixed summation order, so the same result on every run.
  uint pose = gl_GlobalInvocationID.x + gl_WorkGroupID.y * pc.groups_x * ICP_WORKGROUP;
  if (pose >= pc.pose_count) return;
  float v[16];
  for (int k = 0; k < 16; ++k) v[k] = 0.0;
  PoseRows P = poses[pose];
  vec3 pivot = P.pivot.xyz;
  float max_d2 = pc.params0.x * pc.params0.x;
  int n = int(pc.point_count);
  // ICP_BATCH points at a time, each step of the lookup for all of them before the next step, added in point order: the
  // gathers of one step are independent and overlap, where one point's chain (block, voxel, scan point)
  // would wait on each in turn. The loads are unconditional: llvmpipe runs the lanes of a SIMD group
  // through every branch anyway (docs/propose.md, "Kernels").
  int i = 0;
  for (; i + ICP_BATCH <= n; i += ICP_BATCH) {
    Gathered g[ICP_BATCH];
    FieldCell c[ICP_BATCH];
    int l[ICP_BATCH];
    for (int k = 0; k < ICP_BATCH; ++k) g[k] = posePoint(P, i + k);
    for (int k = 0; k < ICP_BATCH; ++k) c[k] = fieldCell(pc.field, g[k].p);
    for (int k = 0; k < ICP_BATCH; ++k) l[k] = fieldLeaf(c[k]);
    for (int k = 0; k < ICP_BATCH; ++k) g[k].qi = fieldVoxel(c[k], l[k]);
    for (int k = 0; k < ICP_BATCH; ++k) fetchScan(g[k]);
    for (int k = 0; k < ICP_BATCH; ++k) addPoint(g[k], pivot, max_d2, v);
  }
  for (; i < n; ++i) {
    Gathered g = posePoint(P, i);
    g.qi = fieldLookup(pc.field, g.p);
    fetchScan(g);
    addPoint(g, pivot, max_d2, v);
  }
  for (int a = 0; a < 4; ++a) out_sys[pose].a[a] = vec4(v[4 * a], v[4 * a + 1], v[4 * a + 2], v[4 * a + 3]);
}
