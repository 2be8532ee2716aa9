// Shared between the C++ host (render/renderer.cpp) and the render_* GLSL shaders (the offscreen
// renderer of the step pictures).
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
#include "glsl_shim.h"

#define RENDER_LOC_POSITION 0
#define RENDER_LOC_NORMAL 1
#define RENDER_LOC_COLOR 2
#define RENDER_LOC_RADIUS 3

RESCAN_SHARED_BEGIN

struct RenderPush {
  mat4 view_proj;  // world -> clip (Vulkan: y down, depth 0..1)
  vec4 light;      // xyz: unit direction towards the light (world); w: ambient share in [0, 1]
  vec4 splat;      // x: pixels per metre at clip w = 1; y, z: min, max splat radius in pixels;
                   // w: 1 when normals are valid (shaded), 0 for flat colour
  vec4 viewport;   // x: 2 / width, y: 2 / height (pixels -> NDC); z, w unused
};

RESCAN_SHARED_END

#ifdef __cplusplus
namespace rescan::shaders {
// Host side of the vertex attributes above (GLSL sees them as separate `in` variables).
struct RenderVertex {
  float position[3];
  float normal[3];
  std::uint8_t rgba[4];
  float radius;
};
}  // namespace rescan::shaders
static_assert(sizeof(rescan::shaders::RenderPush) == 112, "RenderPush must match the GLSL push-constant block");
static_assert(sizeof(rescan::shaders::RenderVertex) == 32, "RenderVertex must be 32 bytes");

// The names render/renderer.cpp uses for these types.
namespace rescan::render::layout {
using shaders::RenderPush;
using shaders::RenderVertex;
using Mat4 = shaders::mat4;
using Vec4 = shaders::vec4;
}  // namespace rescan::render::layout
#endif
#endif
