// Float textures holding the ground's patches for the vertex shader, in the hierarchy's
// order (a patch's slot): control vertices (re-uploaded per frame for an animated
// ground), each slot's 16 control-vertex indices, and what its levels are computed from
// (lod.glsl.ts). Layout matches patchEval.glsl.ts and lod.glsl.ts.
import * as THREE from "three";
import { TEXTURE_WIDTH } from "./patchEval.glsl";

/** Zeroed RGBA float32 data for `count` texels, in whole rows of TEXTURE_WIDTH. */
export function texelArray(count: number): Float32Array {
  return new Float32Array(Math.max(1, Math.ceil(count / TEXTURE_WIDTH)) * TEXTURE_WIDTH * 4);
}

/** RGBA float32 texels for `count` items of `channels` floats each, rows of TEXTURE_WIDTH. */
export function packTexels(values: ArrayLike<number>, channels: number, count: number): Float32Array {
  const out = texelArray(count);
  for (let i = 0; i < count; i++) {
    for (let c = 0; c < channels; c++) out[4 * i + c] = values[channels * i + c];
  }
  return out;
}

/** A texture over `data` (RGBA float32 texels, whole rows of TEXTURE_WIDTH). */
export function floatTexture(data: Float32Array): THREE.DataTexture {
  const texture = new THREE.DataTexture(data, TEXTURE_WIDTH, data.length / (4 * TEXTURE_WIDTH),
    THREE.RGBAFormat, THREE.FloatType);
  texture.minFilter = THREE.NearestFilter;
  texture.magFilter = THREE.NearestFilter;
  texture.generateMipmaps = false;
  texture.needsUpdate = true;
  return texture;
}

/** Texture of control-vertex positions (n_cv x 3 floats). */
export function cvTexture(points: Float32Array): THREE.DataTexture {
  return floatTexture(packTexels(points, 3, points.length / 3));
}

/** Replace the control vertices of an animated ground: the only per-frame upload. */
export function updateCvTexture(texture: THREE.DataTexture, points: Float32Array): void {
  const data = texture.image.data as Float32Array;
  for (let i = 0, n = points.length / 3; i < n; i++) {
    data[4 * i] = points[3 * i];
    data[4 * i + 1] = points[3 * i + 1];
    data[4 * i + 2] = points[3 * i + 2];
  }
  texture.needsUpdate = true;
}

/** Each slot's 16 control-vertex indices (4 texels), slot i holding patch order[i]. */
export function patchTexture(cvIndices: Int32Array, order: Int32Array): THREE.DataTexture {
  const bySlot = new Int32Array(cvIndices.length);
  order.forEach((p, i) => bySlot.set(cvIndices.subarray(16 * p, 16 * p + 16), 16 * i));
  return floatTexture(packTexels(bySlot, 4, bySlot.length / 4));
}

/**
 * What each slot's levels and visibility are computed from, 4 texels: the patch's
 * bounding sphere, the keys of its edges (t=0, s=1, t=1, s=0), (its curvature bound, its
 * edges' shifts as 4 bits each, the cosine and sine of its normal cone's half-angle) and
 * the cone's axis. Written into `out` when given (a new frame row of an animated ground).
 */
export function levelTexels(order: Int32Array, bounds: Float32Array, curvature: Float32Array,
  cones: Float32Array, edgeKey: Int32Array, edgeShift: Int32Array, out?: Float32Array): Float32Array {
  const data = out ?? texelArray(4 * order.length);
  for (let i = 0; i < order.length; i++) {
    const p = order[i], o = 16 * i, a = cones[4 * p + 3];
    for (let c = 0; c < 4; c++) {
      data[o + c] = bounds[4 * p + c];
      data[o + 4 + c] = edgeKey[4 * p + c];
    }
    data[o + 8] = curvature[p];
    data[o + 9] = edgeShift[4 * p] | (edgeShift[4 * p + 1] << 4) | (edgeShift[4 * p + 2] << 8)
      | (edgeShift[4 * p + 3] << 12);
    // A half-angle of pi/2 or more never culls (cosine 0), as in culling.ts.
    data[o + 10] = a >= Math.PI / 2 ? 0 : Math.cos(a);
    data[o + 11] = Math.sin(Math.min(a, Math.PI / 2));
    for (let c = 0; c < 3; c++) data[o + 12 + c] = cones[4 * p + c];
  }
  return data;
}
