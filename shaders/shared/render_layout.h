// Shared between the C++ host (render/renderer.cpp) and the render_* GLSL shaders (issue 8).
// Push constants only (no descriptor sets): one block of 112 bytes (<= the 128 every device offers).
// Vertex layout (both pipelines, binding 0): RenderVertex, 32 bytes, tightly packed:
//   location 0: vec3 position (world, metres)   offset 0,  R32G32B32_SFLOAT
//   location 1: vec3 normal (world, may be 0)   offset 12, R32G32B32_SFLOAT
//   location 2: vec4 colour                     offset 24, R8G8B8A8_UNORM
//   location 3: float radius (metres)           offset 28, R32_SFLOAT
// Points: render_sprites (one vertex per point, gl_PointSize) or render_points (each point's vertex 4 times,
// corner = gl_VertexIndex & 3, indexed triangles: a screen-space square with a round discard).
// Meshes: binding 0 advances per vertex, indexed uint32 triangles.
#ifndef RESCAN_SHADERS_SHARED_RENDER_LAYOUT_H
#define RESCAN_SHADERS_SHARED_RENDER_LAYOUT_H

#define RENDER_LOC_POSITION 0
#define RENDER_LOC_NORMAL 1
#define RENDER_LOC_COLOR 2
#define RENDER_LOC_RADIUS 3

#ifdef __cplusplus
#include <cstdint>
namespace rescan::render::layout {
struct alignas(16) Vec4 {
  float x, y, z, w;
};
struct alignas(16) Mat4 {
  float m[16];  // column-major, as GLSL mat4
};
#define RENDER_VEC4 Vec4
#define RENDER_MAT4 Mat4
#else
#define RENDER_VEC4 vec4
#define RENDER_MAT4 mat4
#endif

struct RenderPush {
  RENDER_MAT4 view_proj;  // world -> clip (Vulkan: y down, depth 0..1)
  RENDER_VEC4 light;      // xyz: unit direction towards the light (world); w: ambient share in [0, 1]
  RENDER_VEC4 splat;      // x: pixels per metre at clip w = 1; y, z: min, max splat radius in pixels;
                          // w: 1 when normals are valid (shaded), 0 for flat colour
  RENDER_VEC4 viewport;   // x: 2 / width, y: 2 / height (pixels -> NDC); z, w unused
};

#ifdef __cplusplus
struct RenderVertex {
  float position[3];
  float normal[3];
  std::uint8_t rgba[4];
  float radius;
};
static_assert(sizeof(RenderPush) == 112, "RenderPush must match the GLSL push-constant block");
static_assert(sizeof(RenderVertex) == 32, "RenderVertex must be 32 bytes");
}  // namespace rescan::render::layout
#endif

#undef RENDER_VEC4
#undef RENDER_MAT4
#endif
