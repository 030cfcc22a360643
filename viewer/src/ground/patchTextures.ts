// Float textures holding the ground's patches for the vertex shader: control vertices
// (re-uploaded per frame for an animated ground) and each patch's 16 control-vertex
// indices. Layout matches patchEval.glsl.ts.
import * as THREE from "three";
import { TEXTURE_WIDTH } from "./patchEval.glsl";

/** RGBA float32 texels for `count` items of `channels` floats each, rows of TEXTURE_WIDTH. */
export function packTexels(values: ArrayLike<number>, channels: number, count: number): Float32Array {
  const rows = Math.max(1, Math.ceil(count / TEXTURE_WIDTH));
  const out = new Float32Array(rows * TEXTURE_WIDTH * 4);
  for (let i = 0; i < count; i++) {
    for (let c = 0; c < channels; c++) out[4 * i + c] = values[channels * i + c];
  }
  return out;
}

function floatTexture(data: Float32Array): THREE.DataTexture {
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

/** Texture of each patch's 16 control-vertex indices (4 texels per patch). */
export function patchTexture(cvIndices: Int32Array): THREE.DataTexture {
  return floatTexture(packTexels(cvIndices, 4, cvIndices.length / 4));
}
