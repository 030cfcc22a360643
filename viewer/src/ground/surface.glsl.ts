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

void main() {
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
uniform int shading;        // 0: lit, 1: flat colour (crack test), 2: lit, tinted by level
uniform vec3 baseColor;
uniform vec3 lightDir;
uniform int tessLevel;

in vec3 vNormal;
in vec3 vWorld;
out vec4 fragColor;

vec3 levelTint(int n) {
  float x = log2(float(n)) / 6.0;
  return mix(vec3(0.2, 0.4, 1.0), vec3(1.0, 0.3, 0.2), x);
}

void main() {
  if (shading == 1) {
    fragColor = vec4(baseColor, 1.0);
    return;
  }
  vec3 n = normalize(vNormal);
  float diffuse = 0.35 + 0.65 * max(dot(n, lightDir), 0.0);
  vec3 albedo = shading == 2 ? levelTint(tessLevel) : baseColor;
  fragColor = vec4(albedo * diffuse, 1.0);
}
`;
