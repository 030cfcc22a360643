// Adaptive tessellation levels. Each patch's grid and each shared edge's level are
// functions of the camera and of data every patch on that edge reads alike, computed in
// the vertex shader (lod.glsl.ts), so there is no per-patch work on the CPU; this module
// holds the edge keys' tables the shader reads, the bound the hierarchy draws with, and
// the same computation on the CPU for the per-patch reference and the tests.
import * as THREE from "three";
import { nearestDepth } from "./spheres";

export const MAX_LEVEL = 64;
const MAX_LOG = Math.log2(MAX_LEVEL);
/** Relative margin of the CPU's bounds over the shader's float32 levels. */
export const BOUND_MARGIN = 1 + 1e-3;

/** The ground's stitching tables (palooza.apps.viewer.stitching). */
export interface EdgeTables {
  /** (n, 4) key of the shared edge each patch edge (t=0, s=1, t=1, s=0) lies on. */
  edgeKey: Int32Array;
  /** (n, 4) log2 of the key edge's length over the patch edge's length. */
  edgeShift: Int32Array;
  keyCount: number;
}

/** Per patch edge (t=0, s=1, t=1, s=0): the control-vertex index of its boundary curve's
 * first row, the step to the next row (across the edge) and along the edge. */
const EDGE_ROWS = [[0, 4, 1], [1, 1, 4], [4, 4, 1], [0, 1, 4]];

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
 * Segments an edge or grid needs so that its piecewise-linear tessellation stays within
 * `errorPx` pixels: the interpolation error of an n x n grid is at most
 * curvature / (8 n^2), curvature = Mss + 2 Mst + Mtt (Filip, Magedson & Markot 1986,
 * "Surface algorithms using bounds on derivatives"), projected at `depth`, the nearest
 * depth of what it bounds; `focal` is pixels per world unit at depth 1. Not clamped
 * (0 for a flat patch); `margin` > 1 gives a bound on the shader's float32 result.
 */
export function density(curvature: number, depth: number, focal: number, errorPx: number,
  margin = 1): number {
  // In the shader's order of operations, so that the two agree but for float32 rounding.
  return Math.ceil(Math.min(Math.sqrt((curvature * (focal / (8 * errorPx))) / depth), 65536) * margin);
}

/** A grid level: `density` clamped to 1..MAX_LEVEL. */
export function patchLevel(curvature: number, depth: number, focal: number, errorPx: number,
  margin = 1): number {
  const n = density(curvature, depth, focal, errorPx, margin);
  return n < 1 ? 1 : n > MAX_LEVEL ? MAX_LEVEL : n;
}

/**
 * Each shared edge (key) gets one level from data all its patch edges read alike: a
 * sphere around its edge curve and the smallest of its patches' curvature bounds
 * scaled to the key's length (4^shift: a bound over half the length is a quarter), so
 * both sides place the same vertices on it (crack-free stitching, as with per-edge
 * tessellation factors in hardware tessellation: Moreton 2001, "Watertight tessellation
 * using forward differencing"). Where patches of different sizes meet along a key
 * (T-junctions of the adaptive patch table) its level is a power of two, so every patch
 * edge on it holds whole segments. A patch's grid is the largest of its own level and
 * its edges' levels.
 */
export class LevelTables {
  /** Per key, 2 texels: its sphere (4), then curvature bound, min log2 level, max log2
   * level, 1 if uniform (all its patch edges of one length: any integer level). */
  readonly keyData: Float32Array;
  /** Per key, this frame row: the sphere around its edge curve (float64, for the
   * hierarchy's bounds). */
  readonly keySphere: Float64Array;
  /** Per patch: the fewest segments its grid takes for its edges' T-junctions. */
  readonly minLevel: Int32Array;
  private bounds: Float32Array = new Float32Array(0);
  private curvature: Float32Array = new Float32Array(0);

  constructor(readonly tables: EdgeTables) {
    const { edgeKey, edgeShift, keyCount } = tables;
    const n = edgeKey.length / 4;
    this.keyData = new Float32Array(8 * keyCount);
    this.keySphere = new Float64Array(4 * keyCount);
    // Every patch edge on a key gets at least one segment, and none more than MAX_LEVEL.
    const minLog = new Int32Array(keyCount), maxLog = new Int32Array(keyCount).fill(1 << 30);
    for (let e = 0; e < 4 * n; e++) {
      const k = edgeKey[e], shift = edgeShift[e];
      if (shift > 15) throw new Error(`edge shift ${shift} does not fit the shader's 4 bits`);
      minLog[k] = Math.max(minLog[k], shift);
      maxLog[k] = Math.min(maxLog[k], shift + MAX_LOG);
    }
    for (let k = 0; k < keyCount; k++) {
      this.keyData.set([minLog[k], maxLog[k], maxLog[k] - MAX_LOG === minLog[k] ? 1 : 0], 8 * k + 5);
    }
    this.minLevel = new Int32Array(n).fill(1);
    for (let e = 0; e < 4 * n; e++) {
      const k = edgeKey[e];
      if (!this.keyData[8 * k + 7]) {
        this.minLevel[e >> 2] = Math.max(this.minLevel[e >> 2], 1 << (minLog[k] - edgeShift[e]));
      }
    }
  }

  /**
   * Fit the keys to this frame row: each key's sphere around its edge curve (the control
   * polygon of the B-spline boundary curve of the patch edge spanning it, which holds the
   * curve) and its curvature bound. `points` are the control vertices, `cvIndex` each
   * patch's 16 (4 j + i: i along s, j along t).
   */
  refit(bounds: Float32Array, curvature: Float32Array, points: Float32Array, cvIndex: Int32Array): void {
    this.bounds = bounds;
    this.curvature = curvature;
    const { edgeKey, edgeShift } = this.tables;
    const { keyData, keySphere } = this;
    for (let k = 0; k < keySphere.length / 4; k++) {
      keySphere[4 * k + 3] = -1;
      keyData[8 * k + 4] = Infinity;
    }
    const q = new Float64Array(12);
    for (let e = 0; e < edgeKey.length; e++) {
      const k = edgeKey[e], p = e >> 2;
      const c = curvature[p] * 4 ** edgeShift[e];
      if (c < keyData[8 * k + 4]) keyData[8 * k + 4] = c;
      if (edgeShift[e] !== 0 || keySphere[4 * k + 3] >= 0) continue;
      // The boundary curve's B-spline control points: rows (or columns) 0-2 or 1-3 of the
      // patch's, weighted 1/6, 4/6, 1/6 (the basis at 0 or 1).
      const [first, across, along] = EDGE_ROWS[e & 3];
      for (let i = 0; i < 4; i++) {
        for (let c3 = 0; c3 < 3; c3++) {
          let v = 0;
          for (let w = 0; w < 3; w++) {
            v += (w === 1 ? 4 : 1) * points[3 * cvIndex[16 * p + first + w * across + i * along] + c3];
          }
          q[3 * i + c3] = v / 6;
        }
      }
      const lo = [0, 1, 2].map((c3) => Math.min(q[c3], q[3 + c3], q[6 + c3], q[9 + c3]));
      const hi = [0, 1, 2].map((c3) => Math.max(q[c3], q[3 + c3], q[6 + c3], q[9 + c3]));
      const cx = (lo[0] + hi[0]) / 2, cy = (lo[1] + hi[1]) / 2, cz = (lo[2] + hi[2]) / 2;
      let r = 0;
      for (let i = 0; i < 4; i++) r = Math.max(r, Math.hypot(q[3 * i] - cx, q[3 * i + 1] - cy, q[3 * i + 2] - cz));
      keySphere.set([cx, cy, cz, r], 4 * k);
    }
    for (let k = 0; k < keySphere.length / 4; k++) {
      for (let c = 0; c < 4; c++) keyData[8 * k + c] = keySphere[4 * k + c];
    }
  }

  /** Level of the patch edges of key k with `shift`, as the shader computes it. */
  private edgeLevel(k: number, shift: number, view: LevelView, margin: number): number {
    const d = this.keyData, o = 8 * k;
    const depth = nearestDepth(d, o, view.eye.x, view.eye.y, view.eye.z,
      view.forward.x, view.forward.y, view.forward.z, view.near);
    const need = Math.max(1, density(d[o + 4], depth, view.focal, view.errorPx, margin));
    if (d[o + 7]) return Math.min(need, MAX_LEVEL);
    const log = Math.min(d[o + 6], Math.max(d[o + 5], 31 - Math.clz32(need)));
    return 1 << (log - shift);
  }

  /**
   * Grid level and the four edge levels of patch p for `view`, written to out[at..at+5):
   * what the shader draws (margin 1), or with margin > 1 a bound on it. `stitch` false
   * gives every edge the patch's own level (to show the cracks that stitching closes).
   */
  levels(p: number, view: LevelView, stitch: boolean, out: Int32Array, at: number, margin = 1): void {
    const b = this.bounds;
    const depth = nearestDepth(b, 4 * p, view.eye.x, view.eye.y, view.eye.z,
      view.forward.x, view.forward.y, view.forward.z, view.near);
    let n = patchLevel(this.curvature[p], depth, view.focal, view.errorPx, margin);
    if (stitch) {
      const { edgeKey, edgeShift } = this.tables;
      for (let e = 0; e < 4; e++) {
        const m = this.edgeLevel(edgeKey[4 * p + e], edgeShift[4 * p + e], view, margin);
        out[at + 1 + e] = m;
        if (m > n) n = m;
      }
    } else {
      for (let e = 0; e < 4; e++) out[at + 1 + e] = n;
    }
    out[at] = n;
  }
}

/** The bound the draws use: a level at least what the shader computes (see BOUND_MARGIN). */
export function levelBound(curvature: number, depth: number, view: LevelView): number {
  return patchLevel(curvature, depth, view.focal, view.errorPx, BOUND_MARGIN);
}
