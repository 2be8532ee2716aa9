#version 450
// Point splats as quads: each point's vertex 4 times (corner = gl_VertexIndex & 3, two indexed
// triangles), expanded in screen space to a square of
// the point's projected radius (clamped to [splat.y, splat.z] pixels); the fragment shader cuts the disc.
#extension GL_GOOGLE_include_directive : require
#include "render_layout.h"

layout(location = RENDER_LOC_POSITION) in vec3 in_position;
layout(location = RENDER_LOC_NORMAL) in vec3 in_normal;
layout(location = RENDER_LOC_COLOR) in vec4 in_color;
layout(location = RENDER_LOC_RADIUS) in float in_radius;

layout(push_constant) uniform Push { RenderPush pc; };

layout(location = 0) out vec3 v_color;
layout(location = 1) out vec2 v_uv;

const vec2 kCorners[4] = vec2[](vec2(-1.0, -1.0), vec2(1.0, -1.0), vec2(-1.0, 1.0), vec2(1.0, 1.0));

void main() {
  vec2 c = kCorners[gl_VertexIndex & 3];
  vec4 clip = pc.view_proj * vec4(in_position, 1.0);
  if (clip.w <= 1e-6) {  // behind the camera: outside the clip volume, culled
    gl_Position = vec4(2.0, 2.0, 2.0, 1.0);
    v_color = vec3(0.0);
    v_uv = c;
    return;
  }
  float r_px = clamp(in_radius * pc.splat.x / clip.w, pc.splat.y, pc.splat.z);
  clip.xy += c * r_px * pc.viewport.xy * clip.w;
  gl_Position = clip;
  float shade = 1.0;
  float len = length(in_normal);
  if (pc.splat.w > 0.5 && len > 1e-6) {
    float d = abs(dot(in_normal / len, pc.light.xyz));  // two-sided: scan normals may face either way
    shade = pc.light.w + (1.0 - pc.light.w) * d;
  }
  v_color = in_color.rgb * shade;
  v_uv = c;
}
