// The one way a shaders/shared/*.h header is read by both GLSL and C++. Every shared header includes
// this file first and is written in GLSL's vocabulary:
//   - numbers both sides need (bindings, workgroup sizes, grid constants) are #define'd, so the same
//     token reaches `layout(binding = ...)` in GLSL and a constant expression in C++;
//   - structs between RESCAN_SHARED_BEGIN and RESCAN_SHARED_END use the GLSL type names vec4, ivec4,
//     mat4 and uint, which C++ gets here as std430-sized types in namespace rescan::shaders;
//   - what only C++ needs (static_asserts on sizes, host-only structs) sits in #ifdef __cplusplus.
// GLSL includes a shared header after `#extension GL_GOOGLE_include_directive : require` (the build
// passes -I shaders/shared to glslangValidator); C++ includes it as "shaders/shared/<name>.h".
#ifndef RESCAN_SHADERS_SHARED_GLSL_SHIM_H
#define RESCAN_SHADERS_SHARED_GLSL_SHIM_H

#ifdef __cplusplus
#include <cstdint>
namespace rescan::shaders {
struct alignas(16) vec4 {
  float x, y, z, w;
};
struct alignas(16) ivec4 {
  std::int32_t x, y, z, w;
};
struct alignas(16) mat4 {
  float m[16];  // column-major, as GLSL's mat4
};
using uint = std::uint32_t;
}  // namespace rescan::shaders
#define RESCAN_SHARED_BEGIN namespace rescan::shaders {
#define RESCAN_SHARED_END }
#else
#define RESCAN_SHARED_BEGIN
#define RESCAN_SHARED_END
#endif

#endif
