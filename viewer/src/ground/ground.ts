// The ground: its patches' textures, culling and levels tied together; `view` runs the
// per-frame CPU work (the hierarchy's top-down culling into ranges of slots) and hands
// the ranges to the draws, whose vertex shader computes each patch's levels.
import * as THREE from "three";
import type { SceneData } from "../sceneData";
import { cullPatches, frustumPlanes, type CullCounts } from "./culling";
import { PatchHierarchy, type HierarchyView } from "./hierarchy";
import { BOUND_MARGIN, LevelTables } from "./lod";
import { cvTexture, floatTexture, levelTexels, patchTexture, texelArray, updateCvTexture } from "./patchTextures";
import { DrawRanges, LimitSurface } from "./surface";

export interface GroundStats extends CullCounts {
  patchesTotal: number;
  /** Triangles of the draws' grids, those collapsed in the shader included. */
  triangles: number;
  /** The finest grid drawn: the level uniform subdivision needs for the same error (per
   * patch with the "flat" culling; a bound on it with the hierarchy)... */
  uniformLevel: number;
  /** ...and the triangles uniform subdivision at that level draws. */
  uniformTriangles: number;
  /** Milliseconds of CPU work in the last view update: culling into ranges... */
  levelsMs: number;
  /** ...and with handing the ranges to the draws. */
  cpuMs: number;
  /** Hierarchy nodes opened (0 for the per-patch culling). */
  nodesVisited: number;
  /** Ranges of slots drawn. */
  ranges: number;
}

export class Ground {
  readonly surface: LimitSurface;
  readonly patchCount: number;
  private readonly cvTex: THREE.DataTexture;
  private readonly patchTex: THREE.DataTexture;
  private readonly levelTex: THREE.DataTexture;
  private readonly keyTex: THREE.DataTexture;
  readonly levels: LevelTables;
  private readonly hierarchy: PatchHierarchy;
  private readonly ranges: DrawRanges;
  private readonly mask: Uint8Array;
  private readonly scratch = new Int32Array(5);
  private fittedRow = -1;
  private frame = 0;
  private lastView: HierarchyView | null = null;
  /** "hierarchy": cull top-down into node ranges; "flat": every patch one by one, each
   * drawn on a grid of its own level (the reference). */
  culling: "hierarchy" | "flat" = "hierarchy";
  /** Draw every patch at one level instead of adaptively (for comparisons). */
  uniformLevel = 0;
  /** Snap edge vertices to shared edge levels; off only to show what cracks look like. */
  stitch = true;

  constructor(private readonly data: SceneData) {
    const g = data.json.ground;
    this.patchCount = g.patchCount;
    this.levels = new LevelTables({
      edgeKey: data.ints("ground.edgeKey"),
      edgeShift: data.ints("ground.edgeShift"),
      keyCount: g.keyCount,
    });
    this.hierarchy = new PatchHierarchy(data.frameSlice("ground.bounds", 0),
      data.frameSlice("ground.cones", 0), this.levels);
    this.cvTex = cvTexture(data.frameSlice("ground.cvFrames", 0));
    this.patchTex = patchTexture(data.ints("ground.cvIndex"), this.hierarchy.order);
    // Filled by `fit` before the first draw.
    this.levelTex = floatTexture(texelArray(4 * g.patchCount));
    this.keyTex = floatTexture(texelArray(2 * g.keyCount));
    this.surface = new LimitSurface({ cv: this.cvTex, patch: this.patchTex, level: this.levelTex,
      key: this.keyTex }, g.patchCount, g.normalSign, g.doubleSided);
    this.ranges = new DrawRanges(g.patchCount);
    this.mask = new Uint8Array(g.patchCount);
  }

  /** Free the ground's textures and draws (before loading another scene). */
  dispose(): void {
    this.surface.dispose();
    for (const t of [this.cvTex, this.patchTex, this.levelTex, this.keyTex]) t.dispose();
  }

  private rowIndex(frame: number): number {
    return this.data.json.ground.animated ? frame : 0;
  }

  /** Show frame index `frame`: an animated ground re-uploads only its control vertices. */
  setFrame(frame: number): void {
    this.frame = this.rowIndex(frame);
    if (this.data.json.ground.animated) updateCvTexture(this.cvTex, this.data.frameSlice("ground.cvFrames", frame));
  }

  /** Fit the hierarchy and the levels' data to the current frame row, if not yet. */
  private fit(bounds: Float32Array, cones: Float32Array, curvature: Float32Array): void {
    if (this.fittedRow === this.frame) return;
    const { levels, hierarchy } = this;
    levels.refit(bounds, curvature, this.data.frameSlice("ground.cvFrames", this.frame),
      this.data.ints("ground.cvIndex"));
    hierarchy.refit(bounds, cones, curvature);
    levelTexels(hierarchy.order, bounds, curvature, cones, levels.tables.edgeKey,
      levels.tables.edgeShift, this.levelTex.image.data as Float32Array);
    (this.keyTex.image.data as Float32Array).set(levels.keyData);
    this.levelTex.needsUpdate = true;
    this.keyTex.needsUpdate = true;
    this.fittedRow = this.frame;
  }

  /**
   * What the last view drew, sorted by patch: (patch, grid level, 4 edge levels, the
   * draw's grid) each, the levels as the shader computes them (lod.ts's mirror).
   */
  drawnLevels(): number[] {
    const view = this.lastView;
    if (!view) return [];
    const rows: number[][] = [];
    const { ranges, scratch } = this, order = this.hierarchy.order;
    for (let r = 0; r < ranges.count; r++) {
      for (let i = ranges.first[r]; i < ranges.first[r] + ranges.size[r]; i++) {
        const p = order[i];
        if (this.uniformLevel > 0) scratch.fill(this.uniformLevel);
        else this.levels.levels(p, view, this.stitch, scratch, 0);
        rows.push([p, ...scratch, ranges.grid[r]]);
      }
    }
    return rows.sort((a, b) => a[0] - b[0]).flat();
  }

  /**
   * For comparing the shader's levels with lod.ts's (test mode, feedback.ts): the level
   * and key texels, the slots of `patches`, the last view's level uniforms, and lod.ts's
   * levels of each (grid level, 4 edge levels) and its bound on them.
   */
  levelQuery(patches: number[]) {
    const view = this.lastView!;
    const slotOf = new Int32Array(this.patchCount);
    this.hierarchy.order.forEach((p, i) => { slotOf[p] = i; });
    const cpu: number[] = [], bound: number[] = [];
    for (const p of patches) {
      this.levels.levels(p, view, this.stitch, this.scratch, 0);
      cpu.push(...this.scratch);
      this.levels.levels(p, view, this.stitch, this.scratch, 0, BOUND_MARGIN);
      bound.push(...this.scratch);
    }
    return {
      levelTexels: this.levelTex.image.data as Float32Array,
      keyTexels: this.keyTex.image.data as Float32Array,
      slots: patches.map((p) => slotOf[p]),
      uniforms: { eye: view.eye.toArray(), forward: view.forward.toArray(), near: view.near,
        scale: view.focal / (8 * view.errorPx), stitch: this.stitch },
      cpu,
      bound,
    };
  }

  /** How many drawn patches use each grid level, and patch edges each edge level. */
  levelHistogram(): { grid: Record<number, number>; edge: Record<number, number> } {
    const grid: Record<number, number> = {}, edge: Record<number, number> = {};
    const rows = this.drawnLevels();
    for (let i = 0; i < rows.length; i += 7) {
      grid[rows[i + 1]] = (grid[rows[i + 1]] ?? 0) + 1;
      for (let e = 2; e < 6; e++) edge[rows[i + e]] = (edge[rows[i + e]] ?? 0) + 1;
    }
    return { grid, edge };
  }

  /** The per-patch reference: every patch culled one by one and drawn on its own level. */
  private cullEachPatch(view: HierarchyView, bounds: Float32Array, cones: Float32Array): CullCounts {
    const counts = cullPatches(bounds, cones, view.eye, view.planes, this.mask);
    const { ranges, scratch, mask } = this, order = this.hierarchy.order;
    ranges.clear();
    for (let i = 0; i < order.length; i++) {
      if (!mask[order[i]]) continue;
      this.levels.levels(order[i], view, this.stitch, scratch, 0, BOUND_MARGIN);
      ranges.add(scratch[0], i, 1);
    }
    return counts;
  }

  /** Cull and choose the draws' grids for `camera` at `errorPx`, then hand them over. */
  view(camera: THREE.PerspectiveCamera, viewportHeight: number, errorPx: number): GroundStats {
    const start = performance.now();
    const bounds = this.data.frameSlice("ground.bounds", this.frame);
    const cones = this.data.frameSlice("ground.cones", this.frame);
    this.fit(bounds, cones, this.data.frameSlice("ground.curvature", this.frame));
    const view: HierarchyView = {
      eye: camera.getWorldPosition(new THREE.Vector3()),
      forward: camera.getWorldDirection(new THREE.Vector3()),
      planes: frustumPlanes(camera),
      focal: viewportHeight / 2 / Math.tan(THREE.MathUtils.degToRad(camera.fov) / 2),
      near: camera.near,
      errorPx,
    };
    this.lastView = view;
    let counts: CullCounts;
    if (this.uniformLevel > 0) {
      this.ranges.clear();
      this.ranges.add(this.uniformLevel, 0, this.patchCount);
      counts = { visible: this.patchCount, outsideFrustum: 0, backFacing: 0 };
    } else if (this.culling === "flat") {
      counts = this.cullEachPatch(view, bounds, cones);
    } else {
      counts = this.hierarchy.cull(view, this.stitch, this.ranges);
    }
    const levelsMs = performance.now() - start;
    const triangles = this.surface.update(this.ranges, {
      eye: view.eye,
      forward: view.forward,
      near: view.near,
      scale: view.focal / (8 * errorPx),
      stitch: this.stitch,
      forcedLevel: this.uniformLevel,
      planes: view.planes,
    });
    let finest = 0;
    for (let r = 0; r < this.ranges.count; r++) finest = Math.max(finest, this.ranges.grid[r]);
    return {
      ...counts,
      uniformLevel: finest,
      uniformTriangles: 2 * finest * finest * this.patchCount,
      levelsMs,
      patchesTotal: this.patchCount,
      triangles,
      cpuMs: performance.now() - start,
      nodesVisited: this.culling === "flat" || this.uniformLevel > 0 ? 0 : this.hierarchy.nodesVisited,
      ranges: this.ranges.count,
    };
  }
}
