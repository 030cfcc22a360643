// A bounding-volume hierarchy over the ground's patches, culled and levelled top-down, so
// the per-frame CPU work follows what is in view rather than the size of the ground.
//
// Patches are sorted by the way they face, then along a Morton curve of their
// bounding-sphere centres, and cut into leaves of LEAF consecutive patches; a complete binary tree over the leaves (heap order)
// holds per node a sphere around its patches' spheres, a cone around their normal cones,
// and the range of their curvature bounds. A node outside the frustum or wholly
// back-facing is skipped with all its patches. A node wholly inside the frustum, wholly
// front-facing and whose level bounds (largest curvature at its nearest depth, smallest
// at its farthest) agree gives that level to all its patches without looking at them
// one by one. Elsewhere the node is opened; at the leaves each patch is tested as the
// flat culling did (culling.ts, lod.ts's patchLevel), so the result is the same.
import * as THREE from "three";
import type { CullCounts } from "./culling";
import { patchLevel } from "./lod";

const LEAF = 16;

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
  /** Patch indices in leaf order; node k's patches are order[first[k] .. last[k]). */
  readonly order: Int32Array;
  /** The patches the last `cull` found visible, count of them in `visibleCount`. */
  readonly visible: Int32Array;
  visibleCount = 0;
  /** The level each visible patch needs (indexed by patch); others are stale. */
  readonly need: Int32Array;
  /** Nodes opened by the last `cull` (its cost, for the stats). */
  nodesVisited = 0;
  private readonly leaves: number;
  private readonly nodes: number;
  private readonly first: Int32Array;
  private readonly last: Int32Array;
  private readonly sphere: Float64Array;
  private readonly cone: Float64Array;
  private readonly curvature: Float64Array;
  private readonly stack: Int32Array;
  private readonly coneCos: Float64Array;
  private readonly coneSin: Float64Array;
  /** Per patch in leaf order, so the leaves read memory in sequence: sphere (4), cone
   * axis (3), curvature bound, and the cosine and sine of the cone's half-angle. */
  private readonly leafData: Float64Array;

  constructor(bounds: Float32Array, cones: Float32Array) {
    const n = bounds.length / 4;
    const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    for (let p = 0; p < n; p++) {
      for (let c = 0; c < 3; c++) {
        lo[c] = Math.min(lo[c], bounds[4 * p + c]);
        hi[c] = Math.max(hi[c], bounds[4 * p + c]);
      }
    }
    const scale = hi.map((h, c) => 1023 / Math.max(h - lo[c], 1e-30));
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
    this.cone = new Float64Array(4 * this.nodes);
    this.curvature = new Float64Array(2 * this.nodes);
    this.coneCos = new Float64Array(this.nodes);
    this.coneSin = new Float64Array(this.nodes);
    this.stack = new Int32Array(64);
    this.leafData = new Float64Array(10 * n);
    this.visible = new Int32Array(n);
    this.need = new Int32Array(n);
  }

  /** Fit every node to this frame's patch spheres, cones and curvature bounds (once per
   * frame of an animated ground; the camera moving needs none of it). */
  refit(bounds: Float32Array, cones: Float32Array, curvature: Float32Array): void {
    const { first, last, sphere, cone, leafData, order } = this;
    for (let i = 0; i < order.length; i++) {
      const p = order[i], a = cones[4 * p + 3];
      leafData.set([bounds[4 * p], bounds[4 * p + 1], bounds[4 * p + 2], bounds[4 * p + 3],
        cones[4 * p], cones[4 * p + 1], cones[4 * p + 2], curvature[p],
        a >= Math.PI / 2 ? 0 : Math.cos(a), Math.sin(Math.min(a, Math.PI / 2))], 10 * i);
    }
    for (let k = this.nodes - 1; k >= 0; k--) {
      if (first[k] >= last[k]) {
        sphere[4 * k + 3] = -1;  // empty
        continue;
      }
      if (k >= this.leaves - 1) {
        this.fitLeaf(k, bounds, cones, curvature);
      } else {
        this.merge(k, 2 * k + 1, 2 * k + 2);
      }
      const a = cone[4 * k + 3];
      this.coneCos[k] = a >= Math.PI / 2 ? 0 : Math.cos(a);
      this.coneSin[k] = Math.sin(Math.min(a, Math.PI / 2));
    }
  }

  private fitLeaf(k: number, bounds: Float32Array, cones: Float32Array, curvature: Float32Array) {
    const { order, first, last, sphere, cone } = this;
    // Sphere: around the box of the patch spheres, grown to hold each of them.
    const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
    let ax = 0, ay = 0, az = 0, cmin = Infinity, cmax = 0, open = false;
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
    }
    const cx = (lo[0] + hi[0]) / 2, cy = (lo[1] + hi[1]) / 2, cz = (lo[2] + hi[2]) / 2;
    let r = 0;
    for (let i = first[k]; i < last[k]; i++) {
      const p = order[i];
      const d = Math.hypot(bounds[4 * p] - cx, bounds[4 * p + 1] - cy, bounds[4 * p + 2] - cz);
      r = Math.max(r, d + bounds[4 * p + 3]);
    }
    sphere.set([cx, cy, cz, r], 4 * k);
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
  }

  private merge(k: number, a: number, b: number) {
    const { sphere, cone, curvature } = this;
    if (sphere[4 * b + 3] < 0) {
      sphere.copyWithin(4 * k, 4 * a, 4 * a + 4);
      cone.copyWithin(4 * k, 4 * a, 4 * a + 4);
      curvature.copyWithin(2 * k, 2 * a, 2 * a + 2);
      return;
    }
    // The smallest sphere around two spheres.
    const dx = sphere[4 * b] - sphere[4 * a], dy = sphere[4 * b + 1] - sphere[4 * a + 1],
      dz = sphere[4 * b + 2] - sphere[4 * a + 2];
    const d = Math.hypot(dx, dy, dz), ra = sphere[4 * a + 3], rb = sphere[4 * b + 3];
    if (d + rb <= ra) sphere.copyWithin(4 * k, 4 * a, 4 * a + 4);
    else if (d + ra <= rb) sphere.copyWithin(4 * k, 4 * b, 4 * b + 4);
    else {
      const r = (d + ra + rb) / 2, t = (r - ra) / d;
      sphere.set([sphere[4 * a] + t * dx, sphere[4 * a + 1] + t * dy, sphere[4 * a + 2] + t * dz,
        r], 4 * k);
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
   * Fill `visible` (and `need` for them) for this view and count the culled patches:
   * the same patches and levels as testing every patch, with work only where the view
   * changes across the ground.
   */
  cull(view: HierarchyView): CullCounts {
    const { order, first, last, sphere, cone, stack, visible, need, coneCos, coneSin } = this;
    const planes = view.planes;
    this.leafOutside = 0;
    this.leafBack = 0;
    const ex = view.eye.x, ey = view.eye.y, ez = view.eye.z;
    const fx = view.forward.x, fy = view.forward.y, fz = view.forward.z;
    const { focal, errorPx, near } = view;
    let count = 0, outside = 0, back = 0, visited = 0;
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
      let front = false;
      const cosA = coneCos[k];
      if (cosA > 0 && dist > r) {
        const sinA = coneSin[k], sinB = r / dist, cosB = Math.sqrt(1 - sinB * sinB);
        const cosSum = cosA * cosB - sinA * sinB, sinSum = sinA * cosB + cosA * sinB;
        const cosG = (cone[4 * k] * dx + cone[4 * k + 1] * dy + cone[4 * k + 2] * dz) / dist;
        if (cosSum > 0 && cosG > sinSum) { back += size; continue; }
        front = cosSum > 0 && -cosG > sinSum;
      }
      if (inside && front) {
        const depth = dx * fx + dy * fy + dz * fz;
        const lo = patchLevel(this.curvature[2 * k], depth + r, focal, errorPx);
        const hi = patchLevel(this.curvature[2 * k + 1], Math.max(depth - r, near), focal, errorPx);
        if (lo === hi) {
          for (let i = first[k]; i < last[k]; i++) {
            const p = order[i];
            visible[count++] = p;
            need[p] = lo;
          }
          continue;
        }
      }
      if (k < this.leaves - 1) {
        stack[top++] = (2 * k + 2) * 2 + inside;
        stack[top++] = (2 * k + 1) * 2 + inside;
        continue;
      }
      count = this.leafPatches(k, inside === 1, view, count);
    }
    this.visibleCount = count;
    this.nodesVisited = visited;
    return { visible: count, outsideFrustum: outside + this.leafOutside, backFacing: back + this.leafBack };
  }

  private leafOutside = 0;
  private leafBack = 0;

  /** The patches of leaf k one by one, as culling.ts's cullPatches and lod.ts test them. */
  private leafPatches(k: number, inside: boolean, view: HierarchyView, count: number): number {
    const { order, first, last, visible, need, leafData: d } = this;
    const planes = view.planes;
    const ex = view.eye.x, ey = view.eye.y, ez = view.eye.z;
    const fx = view.forward.x, fy = view.forward.y, fz = view.forward.z;
    const { near, focal, errorPx } = view;
    let outside = 0, back = 0;
    for (let i = first[k]; i < last[k]; i++) {
      const o = 10 * i;
      const cx = d[o], cy = d[o + 1], cz = d[o + 2], r = d[o + 3];
      if (!inside) {
        let out = false;
        for (let j = 0; j < 24; j += 4) {
          if (planes[j] * cx + planes[j + 1] * cy + planes[j + 2] * cz + planes[j + 3] < -r) {
            out = true;
            break;
          }
        }
        if (out) {
          outside++;
          continue;
        }
      }
      const cosA = d[o + 8];
      const dx = cx - ex, dy = cy - ey, dz = cz - ez;
      const dist = Math.sqrt(dx * dx + dy * dy + dz * dz);
      if (cosA > 0 && dist > r) {
        const sinA = d[o + 9], sinB = r / dist, cosB = Math.sqrt(1 - sinB * sinB);
        const cosSum = cosA * cosB - sinA * sinB, sinSum = sinA * cosB + cosA * sinB;
        const cosG = (d[o + 4] * dx + d[o + 5] * dy + d[o + 6] * dz) / dist;
        if (cosSum > 0 && cosG > sinSum) {
          back++;
          continue;
        }
      }
      const depth = dx * fx + dy * fy + dz * fz - r;
      const p = order[i];
      need[p] = patchLevel(d[o + 7], depth > near ? depth : near, focal, errorPx);
      visible[count++] = p;
    }
    this.leafOutside += outside;
    this.leafBack += back;
    return count;
  }
}
