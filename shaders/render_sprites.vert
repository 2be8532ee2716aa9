#version 450
// Point splats as point sprites: one vertex per point, gl_PointSize the projected diameter
// (clamped to [2 splat.y, 2 splat.z] pixels); the fragment shader cuts the disc. Used when the device has
// largePoints; render_points.vert (instanced quads) otherwise.
#extension GL_GOOGLE_include_directive : require
#include "render_layout.h"

layout(location = RENDER_LOC_POSITION) in vec3 in_position;
layout(location = RENDER_LOC_NORMAL) in vec3 in_normal;
layout(location = RENDER_LOC_COLOR) in vec4 in_color;
layout(location = RENDER_LOC_RADIUS) in float in_radius;

layout(push_constant) uniform Push { RenderPush pc; };

layout(location = 0) out vec3 v_color;

void main() {
  vec4 clip = pc.view_proj * vec4(in_position, 1.0);
  if (clip.w <= 1e-6) {  // behind the camera: outside the clip volume, culled
    gl_Position = vec4(2.0, 2.0, 2.0, 1.0);
    gl_PointSize = 1.0;
    v_color = vec3(0.0);
    return;
  }
  float r_px = clamp(in_radius * pc.splat.x / clip.w, pc.splat.y, pc.splat.z);
  gl_Position = clip;
  gl_PointSize = 2.0 * r_px;
  float shade = 1.0;
  float len = length(in_normal);
  if (pc.splat.w > 0.5 && len > 1e-6) {
    float d = abs(dot(in_normal / len, pc.light.xyz));  // two-sided: scan normals may face either way
    shade = pc.light.w + (1.0 - pc.light.w) * d;
  }
  v_color = in_color.rgb * shade;
}
