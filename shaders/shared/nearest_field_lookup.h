// GLSL only: a field kernel's view of the NearestField, i.e. its three resident buffers at the
// FIELD_BINDING_* numbers (block_table, leaf_voxels, scan) and fieldLookup, the arithmetic of
// rescan::NearestField::lookup (engine/core/nearest_field.h). A kernel includes it once, before its own
// buffers.
#ifndef RESCAN_NEAREST_FIELD_LOOKUP_H
#define RESCAN_NEAREST_FIELD_LOOKUP_H
#include "nearest_field_layout.h"

layout(std430, binding = FIELD_BINDING_BLOCK_TABLE) readonly buffer BlockTable { int block_table[]; };
layout(std430, binding = FIELD_BINDING_LEAF_VOXELS) readonly buffer LeafVoxels { int leaf_voxels[]; };
layout(std430, binding = FIELD_BINDING_SCAN) readonly buffer ScanPoints { PointNormal scan[]; };

int fieldLookup(FieldHeader h, vec3 p) {
  vec3 g = (p - h.origin_inv.xyz) * h.origin_inv.w;
  vec3 lim = vec3(h.dims.xyz * NEAREST_FIELD_LEAF_DIM);
  if (!(all(greaterThanEqual(g, vec3(0.0))) && all(lessThan(g, lim)))) return -1;
  ivec3 c = ivec3(g);
  ivec3 b = c >> NEAREST_FIELD_LEAF_LOG2;
  int leaf = block_table[(b.x * h.dims.y + b.y) * h.dims.z + b.z];
  if (leaf < 0) return -1;
  ivec3 l = c & (NEAREST_FIELD_LEAF_DIM - 1);
  return leaf_voxels[leaf * NEAREST_FIELD_LEAF_VOXELS + (l.x * NEAREST_FIELD_LEAF_DIM + l.y) * NEAREST_FIELD_LEAF_DIM + l.z];
}

#endif
