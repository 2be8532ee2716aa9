#version 450
// Flat, two-sided Lambert shading from the face normal (derivatives of the world position).
#extension GL_GOOGLE_include_directive : require
#include "render_layout.h"

layout(push_constant) uniform Push { RenderPush pc; };

layout(location = 0) in vec3 v_world;
layout(location = 1) in vec3 v_color;
layout(location = 0) out vec4 out_color;

void main() {
  vec3 n = cross(dFdx(v_world), dFdy(v_world));
  float len = length(n);
  float shade = 1.0;
  if (pc.splat.w > 0.5 && len > 1e-20) shade = pc.light.w + (1.0 - pc.light.w) * abs(dot(n / len, pc.light.xyz));
  out_color = vec4(v_color * shade, 1.0);
}
