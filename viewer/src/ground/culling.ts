// Per-patch visibility, recomputed as the camera moves: view-frustum culling of each
// patch's bounding sphere and back-face culling with its cone of normals (Shirman &
// Abi-Ezzi 1993, "The cone of normals technique for fast processing of curved patches").
import * as THREE from "three";

export interface CullCounts {
  visible: number;
  outsideFrustum: number;
  backFacing: number;
}

/** The camera's six frustum planes as (nx, ny, nz, d), inside where n.p + d >= 0. */
export function frustumPlanes(camera: THREE.PerspectiveCamera): Float32Array {
  const m = new THREE.Matrix4().multiplyMatrices(camera.projectionMatrix, camera.matrixWorldInverse);
  const frustum = new THREE.Frustum().setFromProjectionMatrix(m);
  const out = new Float32Array(24);
  frustum.planes.forEach((p, i) => {
    out.set([p.normal.x, p.normal.y, p.normal.z, p.constant], 4 * i);
  });
  return out;
}

/**
 * Mark the patches that may be visible from `eye`.
 *
 * bounds: (n, 4) bounding spheres (centre, radius) containing each patch.
 * cones: (n, 4) cones (unit axis, half-angle in radians) containing each patch's
 *   front-face normals; a half-angle of pi/2 or more never culls.
 * planes: frustumPlanes(camera). visible: output, 1 where the patch is drawn.
 * A patch is back-facing when every direction from the eye to its sphere makes an
 * angle below 90 degrees with every normal in its cone.
 */
export function cullPatches(bounds: Float32Array, cones: Float32Array, eye: THREE.Vector3,
  planes: Float32Array, visible: Uint8Array): CullCounts {
  const n = visible.length;
  let outside = 0, back = 0;
  for (let p = 0; p < n; p++) {
    const cx = bounds[4 * p], cy = bounds[4 * p + 1], cz = bounds[4 * p + 2], r = bounds[4 * p + 3];
    let inFrustum = true;
    for (let k = 0; k < 24; k += 4) {
      if (planes[k] * cx + planes[k + 1] * cy + planes[k + 2] * cz + planes[k + 3] < -r) {
        inFrustum = false;
        break;
      }
    }
    if (!inFrustum) {
      visible[p] = 0;
      outside++;
      continue;
    }
    visible[p] = 1;
    const alpha = cones[4 * p + 3];
    if (alpha >= Math.PI / 2) continue;
    const dx = cx - eye.x, dy = cy - eye.y, dz = cz - eye.z;
    const dist = Math.sqrt(dx * dx + dy * dy + dz * dz);
    if (dist <= r) continue;
    const cosGamma = (cones[4 * p] * dx + cones[4 * p + 1] * dy + cones[4 * p + 2] * dz) / dist;
    const gamma = Math.acos(Math.min(1, Math.max(-1, cosGamma)));
    if (gamma + alpha + Math.asin(r / dist) < Math.PI / 2) {
      visible[p] = 0;
      back++;
    }
  }
  return { visible: n - outside - back, outsideFrustum: outside, backFacing: back };
}
