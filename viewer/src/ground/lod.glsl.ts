// GLSL of the ground's levels (uniforms set in surface.ts, data from patchTextures.ts and
// lod.ts's LevelTables): the same computation as LevelTables.levels, per vertex, so the
// CPU does no per-patch work. Both sides of a shared edge read the same key texels and
// so compute the same edge level. Also the per-patch culling of culling.ts, so that a
// node drawn whole evaluates none of its patches that are out of view.
import { MAX_LEVEL } from "./lod";

export const lodGlsl = /* glsl */ `
uniform highp sampler2D levelTexture; // 4 texels per slot: sphere, edge keys, (curvature, shifts, cone), cone axis
uniform highp sampler2D keyTexture;   // 2 texels per key: sphere, (curvature, min log, max log, uniform)
uniform vec3 lodEye;
uniform vec3 lodForward;              // unit view direction
uniform float lodNear;
uniform float lodScale;               // focal / (8 errorPx): pixels per world unit at depth 1 over 8 px
uniform int stitchEdges;              // 0: every edge at its patch's level (shows cracks)
uniform int forcedLevel;              // > 0: every patch and edge at this level (uniform comparison)
uniform vec4 cullPlanes[6];           // the frustum, inside where dot(xyz, p) + w >= 0

const int MAX_LEVEL = ${MAX_LEVEL};

// Segments that keep a curvature bound within the error target at a sphere's nearest depth.
int density(float curvature, vec4 sphere) {
  float depth = max(dot(sphere.xyz - lodEye, lodForward) - sphere.w, lodNear);
  return int(ceil(min(sqrt(curvature * lodScale / depth), 65536.0)));
}

int edgeLevel(int key, int shift) {
  vec4 params = texel(keyTexture, 2 * key + 1);
  int need = max(1, density(params.x, texel(keyTexture, 2 * key)));
  if (params.w > 0.5) return min(need, MAX_LEVEL);
  int msb = 0;  // floor(log2(need)), exactly (GLSL ES 3.0 has no findMSB)
  while ((need >> (msb + 1)) > 0) msb++;
  int l = clamp(msb, int(params.y), int(params.z));
  return 1 << (l - shift);
}

// Grid level n of the patch in slot s (at most cap, the draw's grid) and its edges' levels m.
void patchLevels(int s, int cap, out int n, out ivec4 m) {
  if (forcedLevel > 0) {
    n = forcedLevel;
    m = ivec4(n);
    return;
  }
  vec4 extra = texel(levelTexture, 4 * s + 2);
  n = clamp(density(extra.x, texel(levelTexture, 4 * s)), 1, MAX_LEVEL);
  if (stitchEdges == 0) {
    m = ivec4(n);
  } else {
    ivec4 keys = ivec4(texel(levelTexture, 4 * s + 1));
    int shifts = int(extra.y);
    for (int e = 0; e < 4; e++) {
      m[e] = edgeLevel(keys[e], (shifts >> (4 * e)) & 15);
      n = max(n, m[e]);
    }
  }
  // The draw's grid bounds n (the CPU's bound has a margin over float32 rounding).
  n = min(n, cap);
}

// Whether the patch in slot s may be visible: its sphere not outside a frustum plane and
// its cone of normals not wholly facing away (culling.ts's per-patch tests, per instance).
bool patchInView(int s) {
  if (forcedLevel > 0) return true;  // the uniform comparison draws every patch
  vec4 sphere = texel(levelTexture, 4 * s);
  for (int j = 0; j < 6; j++) {
    if (dot(cullPlanes[j].xyz, sphere.xyz) + cullPlanes[j].w < -sphere.w) return false;
  }
  vec4 extra = texel(levelTexture, 4 * s + 2);
  vec3 d = sphere.xyz - lodEye;
  float dist = length(d);
  if (extra.z <= 0.0 || dist <= sphere.w) return true;
  float sinB = sphere.w / dist, cosB = sqrt(1.0 - sinB * sinB);
  float cosSum = extra.z * cosB - extra.w * sinB, sinSum = extra.w * cosB + extra.z * sinB;
  float cosG = dot(texel(levelTexture, 4 * s + 3).xyz, d) / dist;
  return !(cosSum > 0.0 && cosG > sinSum);
}
`;
