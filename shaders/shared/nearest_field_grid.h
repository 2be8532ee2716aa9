// The block structure of rescan::NearestField (engine/core/nearest_field.h), written once for the C++
// lookup, the builder (vdb/propose/build_nearest_field.cpp) and the GLSL lookup (nearest_field_lookup.h):
// the grid is cut into blocks of NEAREST_FIELD_LEAF_DIM^3 voxels (an OpenVDB leaf), and each block that
// is near the surface stores NEAREST_FIELD_LEAF_VOXELS entries. Numbers only (no types), so engine/core
// can include it without anything else of shaders/.
#ifndef RESCAN_SHADERS_SHARED_NEAREST_FIELD_GRID_H
#define RESCAN_SHADERS_SHARED_NEAREST_FIELD_GRID_H

#define NEAREST_FIELD_LEAF_LOG2 3                                  // log2 of the block side
#define NEAREST_FIELD_LEAF_DIM (1 << NEAREST_FIELD_LEAF_LOG2)      // voxels per block side: 8
#define NEAREST_FIELD_LEAF_VOXELS (NEAREST_FIELD_LEAF_DIM * NEAREST_FIELD_LEAF_DIM * NEAREST_FIELD_LEAF_DIM)  // 512

#endif
