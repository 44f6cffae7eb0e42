#version 330 core
// Decals fade out with the floor towards its edge (same falloff as floor.frag).
in vec4 v_color;
in vec3 v_position;

uniform vec3 u_center;
uniform float u_extent;

uniform vec4 u_viewport;   // x, y, width, height in pixels
uniform float u_vignette;  // border width as a fraction of the viewport (0: off)

out vec4 frag_color;

// Screen-space fade of the floor towards the viewport's border (figures: panels melt into the paper).
float vignette() {
  if (u_vignette <= 0.0) return 1.0;
  vec2 uv = (gl_FragCoord.xy - u_viewport.xy) / u_viewport.zw;
  vec2 d = min(uv, 1.0 - uv);
  return smoothstep(0.0, u_vignette, min(d.x, d.y * 1.6));
}

void main() {
  float edge = smoothstep(0.55 * u_extent, 0.98 * u_extent, length(v_position.xz - u_center.xz));
  frag_color = vec4(v_color.rgb, v_color.a * (1.0 - edge) * vignette());
}
