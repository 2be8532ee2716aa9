// GLSL only: a field kernel's view of the NearestField, i.e. its three resident buffers at the
// FIELD_BINDING_* numbers (block_table, leaf_voxels, scan) and fieldLookup, the arithmetic of
// rescan::NearestField::lookup (engine/core/nearest_field.h). A kernel includes it once, before its own
// buffers.
#ifndef RESCAN_NEAREST_FIELD_LOOKUP_H
#define RESCAN_NEAREST_FIELD_LOOKUP_H
#include "nearest_field_layout.h"

// Uniform texel buffers (FIELD_TEXEL_FORMAT_* in nearest_field_layout.h), read with texelFetch: on
// llvmpipe a fetch at lane-varying coordinates is one vector gather, a storage-buffer load a loop over the
// lanes with a branch each (docs/propose.md, "Kernels").
layout(binding = FIELD_BINDING_BLOCK_TABLE) uniform isamplerBuffer block_table;
layout(binding = FIELD_BINDING_LEAF_VOXELS) uniform isamplerBuffer leaf_voxels;
layout(binding = FIELD_BINDING_SCAN) uniform samplerBuffer scan;  // PointNormal: texel 2q position, 2q + 1 normal

vec3 scanPoint(int q) { return texelFetch(scan, 2 * q).xyz; }
vec3 scanNormal(int q) { return texelFetch(scan, 2 * q + 1).xyz; }

// Branch-free, as NearestField::lookup: an outside point reads block 0 and a missing leaf reads leaf 0,
// and the result is selected afterwards. llvmpipe runs an invocation group as SIMD lanes, where a branch
// only masks lanes, so the early returns bought nothing and cost the mask bookkeeping.
int fieldLookup(FieldHeader h, vec3 p) {
  vec3 g = (p - h.origin_inv.xyz) * h.origin_inv.w;
  vec3 lim = vec3(h.dims.xyz * NEAREST_FIELD_LEAF_DIM);
  bvec3 ok = bvec3(uvec3(greaterThanEqual(g, vec3(0.0))) & uvec3(lessThan(g, lim)));
  bool in_grid = all(ok);
  ivec3 c = ivec3(mix(vec3(0.0), g, ok));
  ivec3 b = c >> NEAREST_FIELD_LEAF_LOG2;
  int leaf = texelFetch(block_table, in_grid ? (b.x * h.dims.y + b.y) * h.dims.z + b.z : 0).x;
  bool hit = in_grid && leaf >= 0;
  ivec3 l = c & (NEAREST_FIELD_LEAF_DIM - 1);
  int v = texelFetch(leaf_voxels, (hit ? leaf : 0) * NEAREST_FIELD_LEAF_VOXELS + (l.x * NEAREST_FIELD_LEAF_DIM + l.y) * NEAREST_FIELD_LEAF_DIM + l.z).x;
  return hit ? v : -1;
}

#endif
