#version 450
// Round point sprite: discard the square's corners outside the unit disc.
layout(location = 0) in vec3 v_color;
layout(location = 0) out vec4 out_color;

void main() {
  vec2 d = gl_PointCoord * 2.0 - 1.0;
  if (dot(d, d) > 1.0) discard;
  out_color = vec4(v_color, 1.0);
}
