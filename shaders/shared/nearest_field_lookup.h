// GLSL only: NearestField lookup (the arithmetic of rescan::NearestField::lookup in
// engine/core/nearest_field.h). Needs buffers `block_table` and `leaf_voxels` (int arrays) declared
// before inclusion.
#ifndef RESCAN_NEAREST_FIELD_LOOKUP_H
#define RESCAN_NEAREST_FIELD_LOOKUP_H

int fieldLookup(FieldHeader h, vec3 p) {
  vec3 g = (p - h.origin_inv.xyz) * h.origin_inv.w;
  vec3 lim = vec3(h.dims.xyz * 8);
  if (!(all(greaterThanEqual(g, vec3(0.0))) && all(lessThan(g, lim)))) return -1;
  ivec3 c = ivec3(g);
  ivec3 b = c >> 3;
  int leaf = block_table[(b.x * h.dims.y + b.y) * h.dims.z + b.z];
  if (leaf < 0) return -1;
  ivec3 l = c & 7;
  return leaf_voxels[leaf * 512 + (l.x * 8 + l.y) * 8 + l.z];
}

#endif
