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

// The loads of object point i at pose P: posed point p, turned normal n0, the field's point index qi (-1:
// none) with its scan point q and normal n (scan point 0 where qi < 0, discarded by the caller).
struct Gathered {
  vec3 p, n0, q, n;
  int qi;
};
Gathered gatherPoint(PoseRows P, int i) {
  Gathered g;
  vec3 o = texelFetch(object, 2 * i).xyz;
  vec3 on = texelFetch(object, 2 * i + 1).xyz;
  g.p = vec3(dot(P.r0.xyz, o) + P.r0.w, dot(P.r1.xyz, o) + P.r1.w, dot(P.r2.xyz, o) + P.r2.w);
  g.n0 = vec3(dot(P.r0.xyz, on), dot(P.r1.xyz, on), dot(P.r2.xyz, on));
  g.qi = fieldLookup(pc.field, g.p);
  int qs = max(g.qi, 0);
  g.q = scanPoint(qs);
  g.n = scanNormal(qs);
  return g;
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
  // Four points at a time, all their loads first, unconditionally, then added in point order: llvmpipe
  // runs the lanes of a SIMD group through every branch anyway, and four independent chains of dependent
  // gathers (block, voxel, scan point) overlap where one chain would wait on each (docs/propose.md, "Kernels").
  int i = 0;
  for (; i + 4 <= n; i += 4) {
    Gathered g0 = gatherPoint(P, i), g1 = gatherPoint(P, i + 1), g2 = gatherPoint(P, i + 2), g3 = gatherPoint(P, i + 3);
    addPoint(g0, pivot, max_d2, v);
    addPoint(g1, pivot, max_d2, v);
    addPoint(g2, pivot, max_d2, v);
    addPoint(g3, pivot, max_d2, v);
  }
  for (; i < n; ++i) addPoint(gatherPoint(P, i), pivot, max_d2, v);
  for (int a = 0; a < 4; ++a) out_sys[pose].a[a] = vec4(v[4 * a], v[4 * a + 1], v[4 * a + 2], v[4 * a + 3]);
}
