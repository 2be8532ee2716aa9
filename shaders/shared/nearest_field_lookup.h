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

// Branch-free, as NearestField::lookup, in three steps so that a kernel can issue the same step of
// several points back to back (their gathers then overlap): fieldCell (arithmetic), fieldLeaf (a
// block_table gather), fieldVoxel (a leaf_voxels gather). Outside the grid or in a missing block the
// gathers read entry 0 and the result is selected afterwards: llvmpipe runs a SIMD group of invocations
// through every branch anyway.
struct FieldCell {
  ivec3 c;    // voxel coordinates (0 on an axis outside the grid)
  int block;  // index into block_table, -1 outside the grid
};
FieldCell fieldCell(FieldHeader h, vec3 p) {
  vec3 g = (p - h.origin_inv.xyz) * h.origin_inv.w;
  vec3 lim = vec3(h.dims.xyz * NEAREST_FIELD_LEAF_DIM);
  bvec3 ok = bvec3(uvec3(greaterThanEqual(g, vec3(0.0))) & uvec3(lessThan(g, lim)));
  FieldCell cell;
  cell.c = ivec3(mix(vec3(0.0), g, ok));
  ivec3 b = cell.c >> NEAREST_FIELD_LEAF_LOG2;
  cell.block = all(ok) ? (b.x * h.dims.y + b.y) * h.dims.z + b.z : -1;
  return cell;
}
// The leaf number of the cell's block, -1 where there is none.
int fieldLeaf(FieldCell cell) {
  int leaf = texelFetch(block_table, max(cell.block, 0)).x;
  return cell.block >= 0 ? leaf : -1;
}
// The scan point stored at the cell's voxel, -1 where there is none.
int fieldVoxel(FieldCell cell, int leaf) {
  ivec3 l = cell.c & (NEAREST_FIELD_LEAF_DIM - 1);
  int v = texelFetch(leaf_voxels, max(leaf, 0) * NEAREST_FIELD_LEAF_VOXELS + (l.x * NEAREST_FIELD_LEAF_DIM + l.y) * NEAREST_FIELD_LEAF_DIM + l.z).x;
  return leaf >= 0 ? v : -1;
}
int fieldLookup(FieldHeader h, vec3 p) {
  FieldCell cell = fieldCell(h, p);
  return fieldVoxel(cell, fieldLeaf(cell));
}

#endif
