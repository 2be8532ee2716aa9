#version 450
// Self-test of the GPU layer (tests/gpu): out[i] = in[i] * scale + offset, for i < count.
layout(local_size_x = 64) in;
layout(std430, set = 0, binding = 0) readonly buffer In { float values_in[]; };
layout(std430, set = 0, binding = 1) writeonly buffer Out { float values_out[]; };
layout(push_constant) uniform Push { float scale; float offset; uint count; uint pad; } pc;
void main() {
  const uint i = gl_GlobalInvocationID.x;
  if (i < pc.count) values_out[i] = values_in[i] * pc.scale + pc.offset;
}
