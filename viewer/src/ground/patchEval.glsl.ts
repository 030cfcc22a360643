// GLSL shared by the surface shader and the transform-feedback test mode: bicubic
// B-spline patch evaluation from textures (palooza.subdiv.patches.PatchTable layout)
// and the crack-free mapping of a patch's grid vertex to its local (s, t).

/** Texels per row of the control-vertex and patch textures (see patchTextures.ts). */
export const TEXTURE_WIDTH = 1024;

export const patchEvalGlsl = /* glsl */ `
uniform highp sampler2D cvTexture;    // rgb: control vertex position
uniform highp sampler2D patchTexture; // 4 texels per patch (slot): its 16 control-vertex indices

const int TEX_W = ${TEXTURE_WIDTH};

// Texel i of a texture in rows of TEX_W.
vec4 texel(highp sampler2D t, int i) {
  return texelFetch(t, ivec2(i % TEX_W, i / TEX_W), 0);
}

vec3 controlVertex(int i) {
  return texel(cvTexture, i).xyz;
}

// Uniform cubic B-spline weights and their derivatives at t in [0, 1].
void bsplineBasis(float t, out vec4 w, out vec4 dw) {
  float s = 1.0 - t, t2 = t * t, t3 = t2 * t;
  w = vec4(s * s * s, 3.0 * t3 - 6.0 * t2 + 4.0, -3.0 * t3 + 3.0 * t2 + 3.0 * t + 1.0, t3) / 6.0;
  dw = vec4(-s * s, 3.0 * t2 - 4.0 * t, -3.0 * t2 + 2.0 * t + 1.0, t2) / 2.0;
}

// Position and first derivatives of patch p at local (s, t); control vertex i along s
// and j along t is index 4 * j + i of the patch's 16.
void evalPatch(int p, vec2 st, out vec3 P, out vec3 dPds, out vec3 dPdt) {
  vec4 ws, dws, wt, dwt;
  bsplineBasis(st.x, ws, dws);
  bsplineBasis(st.y, wt, dwt);
  P = vec3(0.0); dPds = vec3(0.0); dPdt = vec3(0.0);
  for (int j = 0; j < 4; j++) {
    vec4 ids = texel(patchTexture, 4 * p + j);
    vec3 row = vec3(0.0), drow = vec3(0.0);
    for (int i = 0; i < 4; i++) {
      vec3 c = controlVertex(int(ids[i]));
      row += ws[i] * c;
      drow += dws[i] * c;
    }
    P += wt[j] * row;
    dPds += wt[j] * drow;
    dPdt += dwt[j] * row;
  }
}

// Vertex k of n along an edge whose level is m (a power of two, m <= n): snapped to the
// nearest of the edge's m + 1 lattice points, which both neighbours share exactly.
float snapToEdge(int k, int n, int m) {
  return float((2 * k * m + n) / (2 * n)) / float(m);
}

// Local (s, t) of grid vertex ij of an n x n patch grid whose edges (t = 0, s = 1,
// t = 1, s = 0) have levels m: interior vertices are uniform, edge vertices snapped.
vec2 gridST(ivec2 ij, int n, ivec4 m) {
  vec2 st = vec2(ij) / float(n);
  if (ij.y == 0) st.x = snapToEdge(ij.x, n, m.x);
  if (ij.x == n) st.y = snapToEdge(ij.y, n, m.y);
  if (ij.y == n) st.x = snapToEdge(ij.x, n, m.z);
  if (ij.x == 0) st.y = snapToEdge(ij.y, n, m.w);
  return st;
}
`;
