#version 450
// Peak arithmetic rate of a Vulkan device (bench/peak.h): PEAK_CHAINS independent vec4 fused multiply-add
// chains per invocation, `iterations` trips, one float written per invocation so nothing is optimised away.
#extension GL_GOOGLE_include_directive : require
#include "peak_fma_layout.h"

layout(local_size_x = PEAK_WORKGROUP) in;
layout(std430, set = 0, binding = PEAK_BINDING_OUT) writeonly buffer Out { float values_out[]; };
layout(push_constant) uniform Push { PeakPush pc; };

void main() {
  const uint i = gl_GlobalInvocationID.x;
  if (i >= pc.count) return;
  vec4 acc[PEAK_CHAINS];
  for (int k = 0; k < PEAK_CHAINS; ++k) acc[k] = vec4(float(i & 7u), float(k), 0.5, 0.25) * 1e-3;
  const vec4 m = vec4(pc.m), c = vec4(pc.c);
  for (uint t = 0u; t < pc.iterations; ++t)
    for (int k = 0; k < PEAK_CHAINS; ++k) acc[k] = fma(acc[k], m, c);
  vec4 s = vec4(0.0);
  for (int k = 0; k < PEAK_CHAINS; ++k) s += acc[k];
  values_out[i] = s.x + s.y + s.z + s.w;
}
