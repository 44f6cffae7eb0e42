#version 330 core
// A square floor around u_center, from a unit quad.
layout(location = 0) in vec2 a_corner;  // -1..1

uniform mat4 u_view_proj;
uniform vec3 u_center;
uniform float u_extent;

out vec3 v_position;

void main() {
  vec3 p = u_center + vec3(a_corner.x * u_extent, 0.0, a_corner.y * u_extent);
  v_position = p;
  gl_Position = u_view_proj * vec4(p, 1.0);
}
