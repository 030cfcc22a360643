// Visibility tests: the camera's frustum planes, and the per-patch reference the
// hierarchy (hierarchy.ts, which applies the same tests to its nodes) is checked against:
// view-frustum culling of each patch's bounding sphere and back-face culling with its
// cone of normals (Shirman & Abi-Ezzi 1993, "The cone of normals technique for fast
// processing of curved patches").
import * as THREE from "three";

export interface CullCounts {
  visible: number;
  outsideFrustum: number;
  backFacing: number;
}

const trigCache = new WeakMap<Float32Array, { coneCos: Float32Array; coneSin: Float32Array }>();

/** Cosine and sine of each cone's half-angle, computed once per cone array. */
function coneTrig(cones: Float32Array) {
  let t = trigCache.get(cones);
  if (!t) {
    const n = cones.length / 4;
    t = { coneCos: new Float32Array(n), coneSin: new Float32Array(n) };
    for (let p = 0; p < n; p++) {
      const a = cones[4 * p + 3];
      t.coneCos[p] = a >= Math.PI / 2 ? 0 : Math.cos(a);
      t.coneSin[p] = Math.sin(Math.min(a, Math.PI / 2));
    }
    trigCache.set(cones, t);
  }
  return t;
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
  const { coneCos, coneSin } = coneTrig(cones);
  const ex = eye.x, ey = eye.y, ez = eye.z;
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
    const cosAlpha = coneCos[p];
    if (cosAlpha <= 0) continue;
    const dx = cx - ex, dy = cy - ey, dz = cz - ez;
    const dist = Math.sqrt(dx * dx + dy * dy + dz * dz);
    if (dist <= r) continue;
    // gamma + alpha + beta < 90 degrees without trigonometry: alpha + beta < 90 degrees
    // and cos(gamma) > sin(alpha + beta).
    const sinAlpha = coneSin[p], sinBeta = r / dist, cosBeta = Math.sqrt(1 - sinBeta * sinBeta);
    const cosSum = cosAlpha * cosBeta - sinAlpha * sinBeta;
    const sinSum = sinAlpha * cosBeta + cosAlpha * sinBeta;
    const cosGamma = (cones[4 * p] * dx + cones[4 * p + 1] * dy + cones[4 * p + 2] * dz) / dist;
    if (cosSum > 0 && cosGamma > sinSum) {
      visible[p] = 0;
      back++;
    }
  }
  return { visible: n - outside - back, outsideFrustum: outside, backFacing: back };
}
