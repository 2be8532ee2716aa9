#version 450
// Round splat: discard the square's corners outside the unit disc.
layout(location = 0) in vec3 v_color;
layout(location = 1) in vec2 v_uv;
layout(location = 0) out vec4 out_color;

void main() {
  if (dot(v_uv, v_uv) > 1.0) discard;
  out_color = vec4(v_color, 1.0);
}
