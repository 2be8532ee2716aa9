// Shared by C++ (kernels/) and GLSL (score_poses.comp, icp_step.comp): the NearestField arrays as SSBO
// elements (std430, vec4-padded) and the field header in push constants. Include from GLSL after
// `#extension GL_GOOGLE_include_directive : require`; from C++ as "shaders/shared/nearest_field_layout.h".
#ifndef RESCAN_NEAREST_FIELD_LAYOUT_H
#define RESCAN_NEAREST_FIELD_LAYOUT_H

#ifdef __cplusplus
#include <cstdint>
namespace rescan::shaders {
struct vec4 {
  float x, y, z, w;
};
struct ivec4 {
  std::int32_t x, y, z, w;
};
using uint = std::uint32_t;
#define RESCAN_LAYOUT_END }
#else
#define RESCAN_LAYOUT_END
#endif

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

RESCAN_LAYOUT_END

#ifdef __cplusplus
static_assert(sizeof(rescan::shaders::PointNormal) == 32);
static_assert(sizeof(rescan::shaders::PoseRows) == 64);
static_assert(sizeof(rescan::shaders::FieldHeader) == 32);
#endif

#undef RESCAN_LAYOUT_END
#endif
