#version 330 core
// A checker floor with grid lines, antialiased with screen-space derivatives, fading into the
// background towards its edge and with distance.
in vec3 v_position;

uniform vec3 u_center;
uniform float u_extent;
uniform float u_tile;
uniform float u_line_every;
uniform vec3 u_light;
uniform vec3 u_dark;
uniform vec3 u_line;
uniform vec3 u_background;
uniform vec3 u_eye;

uniform vec4 u_viewport;   // x, y, width, height in pixels
uniform float u_vignette;  // border width as a fraction of the viewport (0: off)

out vec4 frag_color;

float grid_line(vec2 p, float spacing) {
  vec2 q = p / spacing;
  vec2 w = fwidth(q);
  vec2 d = abs(fract(q - 0.5) - 0.5) / max(w, vec2(1e-5));
  return 1.0 - min(min(d.x, d.y), 1.0);
}

// Screen-space fade of the floor towards the viewport's border (figures: panels melt into the paper).
float vignette() {
  if (u_vignette <= 0.0) return 1.0;
  vec2 uv = (gl_FragCoord.xy - u_viewport.xy) / u_viewport.zw;
  vec2 d = min(uv, 1.0 - uv);
  return smoothstep(0.0, u_vignette, min(d.x, d.y * 1.6));
}

void main() {
  vec2 p = v_position.xz;
  // Checker, box-filtered over the pixel footprint so distant tiles melt into grey, not moire.
  vec2 q = p / u_tile;
  vec2 w = max(fwidth(q), vec2(1e-5));
  vec2 i = 2.0 * (abs(fract((q - 0.5 * w) * 0.5) - 0.5) - abs(fract((q + 0.5 * w) * 0.5) - 0.5)) / w;
  float checker = 0.5 - 0.5 * i.x * i.y;
  vec3 color = mix(u_light, u_dark, checker);
  color = mix(color, u_line, grid_line(p, u_line_every) * 0.9);
  float r = length(p - u_center.xz);
  float edge = smoothstep(0.55 * u_extent, 0.98 * u_extent, r);
  float haze = smoothstep(6.0, 30.0, distance(u_eye, v_position));
  color = mix(color, u_background, max(max(edge, haze), 1.0 - vignette()));
  frag_color = vec4(color, 1.0);
}
