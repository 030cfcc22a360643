// Shaders of the ground's limit surface (uniforms set in surface.ts): per instance the
// vertex shader finds its slot in the draw's ranges, drops the patch if it is out of
// view, computes its levels (lod.glsl.ts), collapses the draw's grid to the patch's own
// and evaluates the patch; nothing but the grid (i, j) is per vertex.
import { lodGlsl } from "./lod.glsl";
import { patchEvalGlsl } from "./patchEval.glsl";

export const surfaceVertexShader = /* glsl */ `
${patchEvalGlsl}
${lodGlsl}
uniform int tessLevel;      // grid resolution N of this draw: at least its patches' levels
uniform float normalSign;   // -1 for a left-handed mesh
uniform highp sampler2D rangeTexture; // per range: (first instance, first slot)
uniform int rangeBase;      // this draw's ranges: rangeCount texels from rangeBase,
uniform int rangeCount;     // sorted by first instance

in vec2 grid;               // (i, j) in 0..N

out vec3 vNormal;
out vec3 vWorld;
out vec2 vGrid;
flat out int vLevel;

// The slot this instance draws: binary search for the last range starting at or before it.
int instanceSlot() {
  int lo = 0, hi = rangeCount - 1;
  while (lo < hi) {
    int mid = (lo + hi + 1) / 2;
    if (int(texel(rangeTexture, rangeBase + mid).x) <= gl_InstanceID) lo = mid;
    else hi = mid - 1;
  }
  vec2 range = texel(rangeTexture, rangeBase + lo).xy;
  return int(range.y) + gl_InstanceID - int(range.x);
}

void main() {
  int slot = instanceSlot();
  if (!patchInView(slot)) {
    gl_Position = vec4(0.0, 0.0, 2.0, 1.0);  // beyond the far plane: every triangle clipped
    return;
  }
  int n;
  ivec4 m;
  patchLevels(slot, tessLevel, n, m);
  // Vertex (i, j) of the N-grid to vertex (i', j') of the patch's n-grid, i' = round(i n / N):
  // monotone steps of 0 or 1, so each n-grid triangle is drawn once and the others
  // collapse to lines or points, which draw nothing.
  ivec2 ij = (2 * ivec2(grid) * n + tessLevel) / (2 * tessLevel);
  vGrid = vec2(ij);
  vLevel = n;
  vec2 st = gridST(ij, n, m);
  vec3 P, dPds, dPdt;
  evalPatch(slot, st, P, dPds, dPdt);
  vec3 nrm = cross(dPds, dPdt);
  float len = length(nrm);
  vNormal = len > 0.0 ? normalSign * nrm / len : vec3(0.0);
  vWorld = P;
  gl_Position = projectionMatrix * viewMatrix * vec4(P, 1.0);
}
`;

export const surfaceFragmentShader = /* glsl */ `
uniform int shading;        // 0: lit, 1: flat colour (crack test), 2: lit, tinted by level, grid lines
uniform vec3 baseColor;
uniform vec3 lightDir;
uniform int doubleSided;    // 1: light the side facing the camera

in vec3 vNormal;
in vec3 vWorld;
in vec2 vGrid;
flat in int vLevel;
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
  vec3 albedo = shading == 2 ? levelTint(vLevel) * mix(0.45, 1.0, gridLines(vGrid)) : baseColor;
  fragColor = vec4(albedo * diffuse, 1.0);
}
`;
