#version 450
// Triangle meshes: world position passed on for flat shading from screen-space derivatives.
#extension GL_GOOGLE_include_directive : require
#include "render_layout.h"

layout(location = RENDER_LOC_POSITION) in vec3 in_position;
layout(location = RENDER_LOC_COLOR) in vec4 in_color;

layout(push_constant) uniform Push { RenderPush pc; };

layout(location = 0) out vec3 v_world;
layout(location = 1) out vec3 v_color;

void main() {
  gl_Position = pc.view_proj * vec4(in_position, 1.0);
  v_world = in_position;
  v_color = in_color.rgb;
}
