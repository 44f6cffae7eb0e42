#version 330 core
// Instanced discs lying on the floor: blob shadows and foot-contact markers.
layout(location = 0) in vec2 a_corner;       // -1..1
layout(location = 1) in vec4 i_center_radius;
layout(location = 2) in vec4 i_color;
layout(location = 3) in vec4 i_params;       // x: softness, y: inner radius (ring)

uniform mat4 u_view_proj;

out vec2 v_local;
out vec4 v_color;
out vec2 v_params;
out vec3 v_position;

void main() {
  vec3 p = i_center_radius.xyz + vec3(a_corner.x, 0.0, a_corner.y) * i_center_radius.w;
  v_local = a_corner;
  v_color = i_color;
  v_params = i_params.xy;
  v_position = p;
  gl_Position = u_view_proj * vec4(p, 1.0);
}
