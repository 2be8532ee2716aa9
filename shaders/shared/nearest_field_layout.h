// The NearestField (engine/core/nearest_field.h) as the field kernels (score_poses.comp, icp_step.comp)
// see it: buffer element types (std430, vec4-padded), the field header passed in push constants, and the
// bindings of the three arrays a DeviceField keeps resident (kernels/propose/device_field_gpu.h), read as
// uniform texel buffers of the FIELD_TEXEL_FORMAT_* below. Every
// field kernel binds them at these numbers; its own buffers follow from FIELD_BINDING_FIRST_FREE.
#ifndef RESCAN_NEAREST_FIELD_LAYOUT_H
#define RESCAN_NEAREST_FIELD_LAYOUT_H
#include "glsl_shim.h"
#include "nearest_field_grid.h"

#define FIELD_BINDING_BLOCK_TABLE 0  // int[]: NearestField::block_table
#define FIELD_BINDING_LEAF_VOXELS 1  // int[]: NearestField::leaf_voxels
#define FIELD_BINDING_SCAN 2         // PointNormal[]: NearestField::points and normals
#define FIELD_BINDING_FIRST_FREE 3   // the first binding a kernel uses for its own buffers
// The field's arrays are uniform texel buffers (GLSL isamplerBuffer / samplerBuffer) of these formats:
// VK_FORMAT_R32_SINT for the two int arrays, VK_FORMAT_R32G32B32A32_SFLOAT for PointNormal (two texels).
#ifdef __cplusplus
#define FIELD_TEXEL_FORMAT_INT VK_FORMAT_R32_SINT
#define FIELD_TEXEL_FORMAT_VEC4 VK_FORMAT_R32G32B32A32_SFLOAT
#endif

RESCAN_SHARED_BEGIN

// A point with its unit normal (scan frame or object frame); .w unused (0).
struct PointNormal {
  vec4 p;
  vec4 n;
};

// Rigid pose as three rows of [R | t] (object frame -> scan frame), and the ICP pivot (xyz, w unused).
struct PoseRows {
  vec4 r0;
  vec4 r1;
  vec4 r2;
  vec4 pivot;
};

// Field header (in each kernel's push constants): origin xyz and 1/voxel in w; block dims xyz, w spare.
struct FieldHeader {
  vec4 origin_inv;
  ivec4 dims;
};

RESCAN_SHARED_END

#ifdef __cplusplus
static_assert(sizeof(rescan::shaders::PointNormal) == 32);
static_assert(sizeof(rescan::shaders::PoseRows) == 64);
static_assert(sizeof(rescan::shaders::FieldHeader) == 32);
#endif
#endif
