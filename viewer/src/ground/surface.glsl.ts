// Shaders of the ground's limit surface (uniforms set in surface.ts): the vertex shader
// evaluates the patch at its grid vertex, nothing but the grid (i, j) is per vertex.
import { patchEvalGlsl } from "./patchEval.glsl";

export const surfaceVertexShader = /* glsl */ `
${patchEvalGlsl}
uniform int tessLevel;      // grid resolution n of this draw's patches
uniform float normalSign;   // -1 for a left-handed mesh

in vec2 grid;               // (i, j) in 0..n
in float patchIndex;        // per instance
in vec4 edgeLevels;         // per instance: levels of edges t=0, s=1, t=1, s=0

out vec3 vNormal;
out vec3 vWorld;
out vec2 vGrid;

void main() {
  vGrid = grid;
  vec2 st = gridST(ivec2(grid), tessLevel, ivec4(edgeLevels));
  vec3 P, dPds, dPdt;
  evalPatch(int(patchIndex), st, P, dPds, dPdt);
  vec3 n = cross(dPds, dPdt);
  float len = length(n);
  vNormal = len > 0.0 ? normalSign * n / len : vec3(0.0);
  vWorld = P;
  gl_Position = projectionMatrix * viewMatrix * vec4(P, 1.0);
}
`;

export const surfaceFragmentShader = /* glsl */ `
uniform int shading;        // 0: lit, 1: flat colour (crack test), 2: lit, tinted by level, grid lines
uniform vec3 baseColor;
uniform vec3 lightDir;
uniform int tessLevel;
uniform int doubleSided;    // 1: light the side facing the camera

in vec3 vNormal;
in vec3 vWorld;
in vec2 vGrid;
out vec4 fragColor;

// A distinct hue per level (golden-ratio steps), so neighbouring levels differ.
vec3 levelTint(int n) {
  float h = fract(float(n) * 0.618034);
  return clamp(abs(mod(h * 6.0 + vec3(0.0, 4.0, 2.0), 6.0) - 3.0) - 1.0, 0.0, 1.0) * 0.6 + 0.35;
}

// 0 on the grid's cell edges and diagonals, 1 away from them (one pixel wide lines).
float gridLines(vec2 g) {
  vec2 d = abs(fract(g - 0.5) - 0.5) / fwidth(g);
  float diagonal = abs(fract(g.x - g.y - 0.5) - 0.5) / fwidth(g.x - g.y);
  return clamp(min(min(d.x, d.y), diagonal), 0.0, 1.0);
}

void main() {
  if (shading == 1) {
    fragColor = vec4(baseColor, 1.0);
    return;
  }
  vec3 n = normalize(vNormal);
  if (doubleSided == 1 && dot(n, cameraPosition - vWorld) < 0.0) n = -n;
  float diffuse = 0.35 + 0.65 * max(dot(n, lightDir), 0.0);
  vec3 albedo = shading == 2 ? levelTint(tessLevel) * mix(0.45, 1.0, gridLines(vGrid)) : baseColor;
  fragColor = vec4(albedo * diffuse, 1.0);
}
`;
