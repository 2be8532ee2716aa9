#version 450
// Self-test of the GPU layer (tests/gpu): out[i] = in[i] * scale + offset, for i < count.
#extension GL_GOOGLE_include_directive : require
#include "gpu_selftest_layout.h"

layout(local_size_x = SELFTEST_WORKGROUP) in;
layout(std430, set = 0, binding = SELFTEST_BINDING_IN) readonly buffer In { float values_in[]; };
layout(std430, set = 0, binding = SELFTEST_BINDING_OUT) writeonly buffer Out { float values_out[]; };
layout(push_constant) uniform Push { SelftestPush pc; };
void main() {
  const uint i = gl_GlobalInvocationID.x;
  if (i < pc.count) values_out[i] = values_in[i] * pc.scale + pc.offset;
}
