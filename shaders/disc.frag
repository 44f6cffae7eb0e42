#version 330 core
in vec2 v_local;
in vec4 v_color;
in vec2 v_params;
in vec3 v_position;

uniform vec3 u_center;  // the floor's, for the same edge fade as floor.frag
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
  float d = length(v_local);
  float aa = max(fwidth(d) * 1.2, 1e-4);
  float softness = v_params.x;
  float alpha;
  if (softness > 0.99) {
    // A shadow: Gaussian-like falloff that reaches zero at the rim.
    alpha = exp(-3.0 * d * d) * (1.0 - smoothstep(0.6, 1.0, d));
  } else {
    float edge = max(softness, aa);
    alpha = 1.0 - smoothstep(1.0 - edge, 1.0, d);
  }
  if (v_params.y > 0.0) alpha *= smoothstep(v_params.y - aa, v_params.y + aa, d);
  alpha *= 1.0 - smoothstep(0.55 * u_extent, 0.98 * u_extent, length(v_position.xz - u_center.xz));
  alpha *= vignette();
  if (alpha <= 0.0) discard;
  frag_color = vec4(v_color.rgb, v_color.a * alpha);
}
