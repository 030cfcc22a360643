// A bounding-volume hierarchy over the ground's patches, culled and levelled top-down
// into ranges of slots to draw, so the per-frame CPU work follows the nodes in view,
// not the patches (the patches' own levels are found in the vertex shader).
//
// Patches are sorted by the way they face, then along a Morton curve of their
// bounding-sphere centres (the slots: the order of every per-patch texture), and cut
// into leaves of LEAF consecutive slots; a complete binary tree over the leaves (heap
// order) holds per node a sphere around its patches' spheres, a cone around their normal
// cones (Shirman & Abi-Ezzi 1993), the range of their curvature bounds and a sphere
// around those and their edge keys' spheres. A node outside the frustum or wholly
// back-facing is skipped with all its patches; otherwise it is drawn as one range of
// slots on a grid that bounds every level its patches and their edges take
// (distance-based LOD over a tree, as in CDLOD: Strugar 2009, "Continuous
// distance-dependent level of detail for rendering heightmaps", with the grid collapsed
// per patch in the shader instead of morphed), unless its grid vertices exceed OPEN_COST
// and it is partly outside the frustum or part of it needs a coarser grid: then it is
// opened. Patches that are out of view in a node drawn whole are dropped per instance in
// the vertex shader. A leaf still above SPLIT_COST (near the eye) draws each patch on the
// grid of its own bound, so the per-patch CPU work follows the patches drawn finely,
// which the screen's size bounds, not the ground's.
import * as THREE from "three";
import type { CullCounts } from "./culling";
import { BOUND_MARGIN, levelBound, patchLevel, type LevelTables } from "./lod";
import { encloseSphere, nearestDepth } from "./spheres";
import type { DrawRanges } from "./surface";

const LEAF = 16;
/** Grid vertices (patches x (grid + 1)^2) up to which a node is drawn whole... */
const OPEN_COST = 256;
/** ...and above which a leaf draws each patch on its own bound's grid. */
const SPLIT_COST = 1024;

export interface HierarchyView {
  eye: THREE.Vector3;
  forward: THREE.Vector3;
  planes: Float32Array;
  focal: number;
  near: number;
  errorPx: number;
}

/** Interleave the low 10 bits of x, y, z (a 30-bit Morton code). */
function morton(x: number, y: number, z: number): number {
  const spread = (v: number) => {
    v &= 0x3ff;
    v = (v | (v << 16)) & 0x030000ff;
    v = (v | (v << 8)) & 0x0300f00f;
    v = (v | (v << 4)) & 0x030c30c3;
    return (v | (v << 2)) & 0x09249249;
  };
  return spread(x) | (spread(y) << 1) | (spread(z) << 2);
}

export class PatchHierarchy {
  /** The patch in each slot; node k holds slots first[k] .. last[k]). */
  readonly order: Int32Array;
  /** Nodes opened by the last `cull` (its cost, for the stats). */
  nodesVisited = 0;
  private readonly leaves: number;
  private readonly nodes: number;
  private readonly first: Int32Array;
  private readonly last: Int32Array;
  private readonly sphere: Float64Array;
  private readonly levelSphere: Float64Array;
  private readonly cone: Float64Array;
  private readonly curvature: Float64Array;
  private readonly minLevel: Int32Array;
  private readonly stack: Int32Array;
  private readonly coneCos: Float64Array;
  private readonly coneSin: Float64Array;

  private readonly scratch = new Int32Array(5);

  constructor(bounds: Float32Array, cones: Float32Array, private readonly levels: LevelTables) {
    const n = bounds.length / 4;
    const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    for (let p = 0; p < n; p++) {
      for (let c = 0; c < 3; c++) {
        lo[c] = Math.min(lo[c], bounds[4 * p + c]);
        hi[c] = Math.max(hi[c], bounds[4 * p + c]);
      }
    }
    // One scale for the three axes, so that leaves are compact in space (a terrain's
    // small height range stretched to the full code would order its patches by height).
    const extent = Math.max(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], 1e-30);
    const scale = [0, 1, 2].map(() => 1023 / extent);
    // Patches are grouped first by the way they face (the cone axis's main direction,
    // six ways, or none), so the two sides of a thin shell (a board's top and underside)
    // fall in different nodes and a node can be wholly back-facing; then along the curve.
    const codes = new Float64Array(n);
    for (let p = 0; p < n; p++) {
      const ax = cones[4 * p], ay = cones[4 * p + 1], az = cones[4 * p + 2];
      const m = Math.max(Math.abs(ax), Math.abs(ay), Math.abs(az));
      const facing = cones[4 * p + 3] >= Math.PI / 2 ? 6
        : m === Math.abs(ax) ? (ax < 0 ? 1 : 0) : m === Math.abs(ay) ? (ay < 0 ? 3 : 2) : (az < 0 ? 5 : 4);
      codes[p] = facing * 2 ** 30 + morton((bounds[4 * p] - lo[0]) * scale[0],
        (bounds[4 * p + 1] - lo[1]) * scale[1], (bounds[4 * p + 2] - lo[2]) * scale[2]);
    }
    this.order = Int32Array.from({ length: n }, (_, p) => p).sort((a, b) => codes[a] - codes[b] || a - b);
    this.leaves = 1 << Math.max(0, Math.ceil(Math.log2(Math.max(1, Math.ceil(n / LEAF)))));
    this.nodes = 2 * this.leaves - 1;
    this.first = new Int32Array(this.nodes);
    this.last = new Int32Array(this.nodes);
    for (let k = this.nodes - 1; k >= 0; k--) {
      if (k >= this.leaves - 1) {
        const leaf = k - (this.leaves - 1);
        this.first[k] = Math.min(leaf * LEAF, n);
        this.last[k] = Math.min((leaf + 1) * LEAF, n);
      } else {
        this.first[k] = this.first[2 * k + 1];
        this.last[k] = this.last[2 * k + 2];
      }
    }
    this.sphere = new Float64Array(4 * this.nodes);
    this.levelSphere = new Float64Array(4 * this.nodes);
    this.cone = new Float64Array(4 * this.nodes);
    this.curvature = new Float64Array(2 * this.nodes);
    this.minLevel = new Int32Array(this.nodes);
    this.coneCos = new Float64Array(this.nodes);
    this.coneSin = new Float64Array(this.nodes);
    this.stack = new Int32Array(64);
  }

  /** Fit every node to this frame's patch spheres, cones and curvature bounds and to the
   * keys' spheres of the level tables (refitted first; once per frame of an animated ground). */
  refit(bounds: Float32Array, cones: Float32Array, curvature: Float32Array): void {
    const levels = this.levels;
    const { first, last, sphere, levelSphere, cone } = this;
    for (let k = this.nodes - 1; k >= 0; k--) {
      if (first[k] >= last[k]) {
        sphere[4 * k + 3] = -1;  // empty
        levelSphere[4 * k + 3] = -1;
        continue;
      }
      if (k >= this.leaves - 1) {
        this.fitLeaf(k, bounds, cones, curvature, levels);
      } else {
        this.merge(k, 2 * k + 1, 2 * k + 2);
      }
      const a = cone[4 * k + 3];
      this.coneCos[k] = a >= Math.PI / 2 ? 0 : Math.cos(a);
      this.coneSin[k] = Math.sin(Math.min(a, Math.PI / 2));
    }
  }

  private fitLeaf(k: number, bounds: Float32Array, cones: Float32Array, curvature: Float32Array,
    levels: LevelTables) {
    const { order, first, last, sphere, cone } = this;
    const keys = levels.tables.edgeKey, keySphere = levels.keySphere;
    // Sphere: around the box of the patch spheres, grown to hold each of them.
    const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    let ax = 0, ay = 0, az = 0, cmin = Infinity, cmax = 0, open = false, minLevel = 1;
    for (let i = first[k]; i < last[k]; i++) {
      const p = order[i];
      for (let c = 0; c < 3; c++) {
        lo[c] = Math.min(lo[c], bounds[4 * p + c] - bounds[4 * p + 3]);
        hi[c] = Math.max(hi[c], bounds[4 * p + c] + bounds[4 * p + 3]);
      }
      if (cones[4 * p + 3] >= Math.PI / 2) open = true;
      ax += cones[4 * p]; ay += cones[4 * p + 1]; az += cones[4 * p + 2];
      cmin = Math.min(cmin, curvature[p]);
      cmax = Math.max(cmax, curvature[p]);
      minLevel = Math.max(minLevel, levels.minLevel[p]);
    }
    const cx = (lo[0] + hi[0]) / 2, cy = (lo[1] + hi[1]) / 2, cz = (lo[2] + hi[2]) / 2;
    let r = 0;
    for (let i = first[k]; i < last[k]; i++) {
      const p = order[i];
      const d = Math.hypot(bounds[4 * p] - cx, bounds[4 * p + 1] - cy, bounds[4 * p + 2] - cz);
      r = Math.max(r, d + bounds[4 * p + 3]);
    }
    sphere.set([cx, cy, cz, r], 4 * k);
    // The level sphere: that, grown to hold the spheres of the patches' edge keys.
    const ls = this.levelSphere;
    ls.set([cx, cy, cz, r], 4 * k);
    for (let i = first[k]; i < last[k]; i++) {
      for (let e = 4 * order[i]; e < 4 * order[i] + 4; e++) encloseSphere(ls, 4 * k, keySphere, 4 * keys[e]);
    }
    const len = Math.hypot(ax, ay, az);
    let half = Math.PI;
    if (!open && len > 0) {
      ax /= len; ay /= len; az /= len;
      half = 0;
      for (let i = first[k]; i < last[k]; i++) {
        const p = order[i];
        const dot = ax * cones[4 * p] + ay * cones[4 * p + 1] + az * cones[4 * p + 2];
        half = Math.max(half, Math.acos(Math.min(1, Math.max(-1, dot))) + cones[4 * p + 3]);
      }
    }
    cone.set([ax, ay, az, half], 4 * k);
    this.curvature[2 * k] = cmin;
    this.curvature[2 * k + 1] = cmax;
    this.minLevel[k] = minLevel;
  }

  private merge(k: number, a: number, b: number) {
    const { sphere, levelSphere, cone, curvature } = this;
    for (const s of [sphere, levelSphere]) {
      s.copyWithin(4 * k, 4 * a, 4 * a + 4);
      encloseSphere(s, 4 * k, s, 4 * b);
    }
    this.minLevel[k] = Math.max(this.minLevel[a], this.minLevel[b]);
    if (sphere[4 * b + 3] < 0) {
      cone.copyWithin(4 * k, 4 * a, 4 * a + 4);
      curvature.copyWithin(2 * k, 2 * a, 2 * a + 2);
      return;
    }
    // A cone around two cones: about the bisector of their axes.
    const ha = cone[4 * a + 3], hb = cone[4 * b + 3];
    let ax = cone[4 * a] + cone[4 * b], ay = cone[4 * a + 1] + cone[4 * b + 1],
      az = cone[4 * a + 2] + cone[4 * b + 2];
    const len = Math.hypot(ax, ay, az);
    let half = Math.PI;
    if (ha < Math.PI / 2 && hb < Math.PI / 2 && len > 1e-9) {
      ax /= len; ay /= len; az /= len;
      const toA = Math.acos(Math.min(1, ax * cone[4 * a] + ay * cone[4 * a + 1] + az * cone[4 * a + 2]));
      const toB = Math.acos(Math.min(1, ax * cone[4 * b] + ay * cone[4 * b + 1] + az * cone[4 * b + 2]));
      half = Math.max(toA + ha, toB + hb);
    }
    cone.set([ax, ay, az, half], 4 * k);
    curvature[2 * k] = Math.min(curvature[2 * a], curvature[2 * b]);
    curvature[2 * k + 1] = Math.max(curvature[2 * a + 1], curvature[2 * b + 1]);
  }

  /**
   * Fill `ranges` with the slots to draw for this view, each range on a grid at least
   * the level the shader gives each of its patches, and count the patches culled. Culling
   * is conservative: a patch is left out only with a node outside the frustum or wholly
   * back-facing.
   */
  cull(view: HierarchyView, stitch: boolean, ranges: DrawRanges): CullCounts {
    const { order, first, last, sphere, levelSphere, cone, curvature, minLevel, stack,
      coneCos, coneSin, levels, scratch } = this;
    const planes = view.planes;
    const ex = view.eye.x, ey = view.eye.y, ez = view.eye.z;
    const fx = view.forward.x, fy = view.forward.y, fz = view.forward.z;
    const { focal, errorPx, near } = view;
    const openBelow = this.leaves - 1;
    let drawn = 0, outside = 0, back = 0, visited = 0;
    ranges.clear();
    // Stack entries: node index * 2 + (1 if wholly inside the frustum).
    let top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const entry = stack[--top];
      const k = entry >> 1;
      let inside = entry & 1;
      visited++;
      const size = last[k] - first[k];
      if (size <= 0) continue;
      const cx = sphere[4 * k], cy = sphere[4 * k + 1], cz = sphere[4 * k + 2], r = sphere[4 * k + 3];
      if (!inside) {
        let all = 1;
        let out = false;
        for (let j = 0; j < 24; j += 4) {
          const s = planes[j] * cx + planes[j + 1] * cy + planes[j + 2] * cz + planes[j + 3];
          if (s < -r) { out = true; break; }
          if (s < r) all = 0;
        }
        if (out) { outside += size; continue; }
        inside = all;
      }
      // Cone of the node against the directions from the eye to its sphere.
      const dx = cx - ex, dy = cy - ey, dz = cz - ez;
      const dist = Math.sqrt(dx * dx + dy * dy + dz * dz);
      const cosA = coneCos[k];
      if (cosA > 0 && dist > r) {
        const sinA = coneSin[k], sinB = r / dist, cosB = Math.sqrt(1 - sinB * sinB);
        const cosSum = cosA * cosB - sinA * sinB, sinSum = sinA * cosB + cosA * sinB;
        const cosG = (cone[4 * k] * dx + cone[4 * k + 1] * dy + cone[4 * k + 2] * dz) / dist;
        if (cosSum > 0 && cosG > sinSum) { back += size; continue; }
      }
      // The grid: the largest level at the level sphere's nearest depth (a bound on the
      // patches' and their edges' levels); the smallest own level, at the farthest depth.
      let grid = levelBound(curvature[2 * k + 1], nearestDepth(levelSphere, 4 * k, ex, ey, ez,
        fx, fy, fz, near), view);
      if (minLevel[k] > grid) grid = minLevel[k];
      if (k < openBelow && size * (grid + 1) * (grid + 1) > OPEN_COST) {
        const far = dx * fx + dy * fy + dz * fz + r;
        const low = patchLevel(curvature[2 * k], far > near ? far : near, focal, errorPx);
        if (low < grid || !inside) {
          stack[top++] = (2 * k + 2) * 2 + inside;
          stack[top++] = (2 * k + 1) * 2 + inside;
          continue;
        }
      }
      drawn += size;
      if (k >= openBelow && size * (grid + 1) * (grid + 1) > SPLIT_COST) {
        // An expensive leaf (near the eye): each patch on the grid of its own bound.
        for (let i = first[k]; i < last[k]; i++) {
          levels.levels(order[i], view, stitch, scratch, 0, BOUND_MARGIN);
          ranges.add(scratch[0], i, 1);
        }
        continue;
      }
      ranges.add(grid, first[k], size);
    }
    this.nodesVisited = visited;
    return { visible: drawn, outsideFrustum: outside, backFacing: back };
  }
}
