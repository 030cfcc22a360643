// Adaptive tessellation levels: each visible patch gets the grid resolution that keeps
// its screen-space error under a pixel target, and each patch edge a power-of-two level
// computed once per shared edge, so both neighbours place identical vertices on it.
import * as THREE from "three";

export const MAX_LEVEL = 64;

/** The ground's stitching tables (palooza.apps.viewer.stitching). */
export interface EdgeTables {
  /** (n, 4) key of the shared edge each patch edge (t=0, s=1, t=1, s=0) lies on. */
  edgeKey: Int32Array;
  /** (n, 4) log2 of the key edge's length over the patch edge's length. */
  edgeShift: Int32Array;
  keyCount: number;
}

export interface LevelView {
  eye: THREE.Vector3;
  /** Unit view direction. */
  forward: THREE.Vector3;
  /** Pixels per world unit at depth 1: (viewport height / 2) / tan(fov / 2). */
  focal: number;
  near: number;
  errorPx: number;
}

/**
 * Grid resolution so that a patch's piecewise-linear tessellation stays within
 * `errorPx` pixels: the interpolation error of an n x n grid is at most
 * curvature / (8 n^2), curvature = Mss + 2 Mst + Mtt (Filip, Magedson & Markot 1986,
 * "Surface algorithms using bounds on derivatives"), projected at `depth`, the patch's
 * nearest depth; `focal` is pixels per world unit at depth 1.
 */
export function patchLevel(curvature: number, depth: number, focal: number, errorPx: number): number {
  const n = Math.ceil(Math.sqrt((curvature * focal) / (8 * errorPx * depth)));
  return n < 1 ? 1 : n > MAX_LEVEL ? MAX_LEVEL : n;
}

/** Levels of every patch and patch edge for one view; scratch arrays are kept. */
export class LevelSolver {
  readonly tessLevel: Int32Array;
  readonly edgeLevel: Int32Array;
  private readonly keyNeed: Float64Array;
  private readonly keyMinLog: Int32Array;
  private readonly keyMaxLog: Int32Array;
  /** Per patch edge: 2^shift, and whether its key is uniform: all its patch edges have
   * the same length, so it takes any integer level (not only powers of two). */
  private readonly edgeScale: Float64Array;
  private readonly edgeUniform: Uint8Array;

  constructor(private readonly tables: EdgeTables) {
    const n = tables.edgeKey.length / 4;
    this.tessLevel = new Int32Array(n);
    this.edgeLevel = new Int32Array(4 * n);
    this.keyNeed = new Float64Array(tables.keyCount).fill(Infinity);
    // Every patch edge on a key gets at least one segment, and none more than MAX_LEVEL.
    this.keyMinLog = new Int32Array(tables.keyCount);
    this.keyMaxLog = new Int32Array(tables.keyCount).fill(1 << 30);
    const maxLog = Math.log2(MAX_LEVEL);
    for (let e = 0; e < 4 * n; e++) {
      const k = tables.edgeKey[e], shift = tables.edgeShift[e];
      this.keyMinLog[k] = Math.max(this.keyMinLog[k], shift);
      this.keyMaxLog[k] = Math.min(this.keyMaxLog[k], shift + maxLog);
    }
    this.edgeScale = new Float64Array(4 * n);
    this.edgeUniform = new Uint8Array(4 * n);
    for (let e = 0; e < 4 * n; e++) {
      const k = tables.edgeKey[e];
      this.edgeScale[e] = 2 ** tables.edgeShift[e];
      this.edgeUniform[e] = this.keyMaxLog[k] - maxLog === this.keyMinLog[k] ? 1 : 0;
    }
  }

  /**
   * Fill tessLevel and edgeLevel for the `count` visible patches listed in `visible`,
   * whose own levels are `need[p]`. A patch's grid follows its own need; each shared
   * edge takes the coarser of its visible patches' needs, the same number for both, and
   * the finer grid's edge vertices snap to it in the shader. Where patches of different
   * sizes meet along an edge (T-junctions of the adaptive patch table) the edge level is
   * a power of two per unit of the key edge, so every patch edge on it holds whole
   * segments. Only the visible patches' entries are written (others are stale). Returns
   * the largest level any visible patch needs: the level uniform subdivision would need.
   */
  stitch(visible: Int32Array, count: number, need: Int32Array): number {
    const { edgeKey, edgeShift } = this.tables;
    const { tessLevel, edgeLevel, keyNeed, keyMinLog, keyMaxLog, edgeScale, edgeUniform } = this;
    let uniform = 0;
    for (let i = 0; i < count; i++) {
      const p = visible[i], level = need[p];
      tessLevel[p] = level;
      if (level > uniform) uniform = level;
      for (let e = 4 * p; e < 4 * p + 4; e++) {
        const k = edgeKey[e], density = level * edgeScale[e];
        if (density < keyNeed[k]) keyNeed[k] = density;
      }
    }
    for (let i = 0; i < count; i++) {
      const p = visible[i];
      let level = tessLevel[p];
      for (let e = 4 * p; e < 4 * p + 4; e++) {
        const k = edgeKey[e];
        let m: number;
        if (edgeUniform[e]) {
          m = keyNeed[k] / edgeScale[e];
        } else {
          const log = Math.min(keyMaxLog[k], Math.max(keyMinLog[k], Math.floor(Math.log2(keyNeed[k]))));
          m = 1 << (log - edgeShift[e]);
        }
        edgeLevel[e] = m;
        if (m > level) level = m;
      }
      tessLevel[p] = level;
    }
    // Only the keys touched go back to "no need", so the cost follows the visible patches.
    for (let i = 0; i < count; i++) {
      for (let e = 4 * visible[i]; e < 4 * visible[i] + 4; e++) keyNeed[edgeKey[e]] = Infinity;
    }
    return uniform;
  }
}

/**
 * Levels of every patch one by one, for the flat culling's mask (the reference the
 * hierarchy is checked against): lists the visible patches in `out` with their own
 * levels in `need`; returns how many.
 */
export function patchNeeds(curvature: Float32Array, bounds: Float32Array, visibleMask: Uint8Array,
  view: LevelView, out: Int32Array, need: Int32Array): number {
  const ex = view.eye.x, ey = view.eye.y, ez = view.eye.z;
  const fx = view.forward.x, fy = view.forward.y, fz = view.forward.z;
  let count = 0;
  for (let p = 0; p < visibleMask.length; p++) {
    if (!visibleMask[p]) continue;
    // The patch's nearest depth along the view direction.
    const depth = (bounds[4 * p] - ex) * fx + (bounds[4 * p + 1] - ey) * fy
      + (bounds[4 * p + 2] - ez) * fz - bounds[4 * p + 3];
    need[p] = patchLevel(curvature[p], depth > view.near ? depth : view.near, view.focal, view.errorPx);
    out[count++] = p;
  }
  return count;
}
