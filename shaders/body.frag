#version 330 core
// Soft studio lighting: a key light from the upper left of the camera, a sky/ground hemisphere,
// a faint fill and rim, in linear space; colours arrive linear (body.vert converts the instance's
// sRGB colour once per vertex rather than per fragment) and leave in sRGB.
in vec3 v_normal;
in vec3 v_position;
in vec4 v_color;  // linear rgb

uniform vec3 u_eye;
uniform vec3 u_light_dir;  // unit, towards the light
uniform vec3 u_fill_dir;   // unit, towards the fill light
uniform float u_floor_y;

out vec4 frag_color;

vec3 to_srgb(vec3 c) { return pow(c, vec3(1.0 / 2.2)); }

void main() {
  vec3 n = normalize(v_normal);
  vec3 v = normalize(u_eye - v_position);
  vec3 base = v_color.rgb;
  float key = max(dot(n, u_light_dir), 0.0);
  float fill = max(dot(n, u_fill_dir), 0.0);
  vec3 hemi = mix(vec3(0.20, 0.19, 0.18), vec3(0.55, 0.57, 0.62), n.y * 0.5 + 0.5);
  vec3 h = normalize(u_light_dir + v);
  float spec = pow(max(dot(n, h), 0.0), 40.0) * 0.22;
  float facing = 1.0 - max(dot(n, v), 0.0);
  float rim = facing * facing * facing * 0.12;
  // Near the floor the body gets a little contact darkening, as under real studio light.
  float ground = mix(0.78, 1.0, clamp((v_position.y - u_floor_y) / 0.35, 0.0, 1.0));
  vec3 lit = base * (hemi + key * vec3(1.0, 0.97, 0.92) * 0.95 + fill * vec3(0.85, 0.9, 1.0) * 0.22) * ground;
  lit += vec3(spec + rim);
  frag_color = vec4(to_srgb(lit), v_color.a);
}
