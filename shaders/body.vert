#version 330 core
// Instanced capsules (bones) and spheres (joints: a == b). Each vertex is a unit direction in the
// capsule's frame (y along the axis) and the end it belongs to; the instance gives both ends, the
// radius and the colour, so one mesh draws every bone length.
layout(location = 0) in vec3 a_dir;
layout(location = 1) in float a_end;
layout(location = 2) in vec4 i_a_radius;  // xyz: end a, w: radius
layout(location = 3) in vec4 i_b;         // xyz: end b
layout(location = 4) in vec4 i_color;

uniform mat4 u_view_proj;

out vec3 v_normal;
out vec3 v_position;
out vec4 v_color;  // rgb in linear space (converted here: it is constant over an instance)

void main() {
  vec3 a = i_a_radius.xyz;
  vec3 b = i_b.xyz;
  float radius = i_a_radius.w;
  vec3 axis = b - a;
  float len = length(axis);
  vec3 y = len > 1e-5 ? axis / len : vec3(0.0, 1.0, 0.0);
  vec3 helper = abs(y.y) < 0.95 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0);
  vec3 x = normalize(cross(helper, y));
  vec3 z = cross(x, y);
  vec3 n = a_dir.x * x + a_dir.y * y + a_dir.z * z;
  vec3 p = mix(a, b, a_end) + radius * n;
  v_normal = n;
  v_position = p;
  v_color = vec4(pow(i_color.rgb, vec3(2.2)), i_color.a);
  gl_Position = u_view_proj * vec4(p, 1.0);
}
