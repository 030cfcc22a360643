// The ground: its patches' textures, culling and levels tied together; `view` runs the
// per-frame CPU work (culling, then levels) and regroups the draws.
import * as THREE from "three";
import type { SceneData } from "../sceneData";
import { cullPatches, frustumPlanes, type CullCounts } from "./culling";
import { PatchHierarchy, type HierarchyView } from "./hierarchy";
import { LevelSolver, patchNeeds } from "./lod";
import { cvTexture, patchTexture, updateCvTexture } from "./patchTextures";
import { LimitSurface } from "./surface";

export interface GroundStats extends CullCounts {
  patchesTotal: number;
  triangles: number;
  /** Triangles uniform subdivision needs for the same error everywhere in view. */
  uniformTriangles: number;
  uniformLevel: number;
  /** Milliseconds of CPU work in the last view update: culling and levels... */
  levelsMs: number;
  /** ...and with the regrouping of the draws' instance data. */
  cpuMs: number;
  /** Hierarchy nodes opened (0 for the flat culling). */
  nodesVisited: number;
}

export class Ground {
  readonly surface: LimitSurface;
  readonly patchCount: number;
  private readonly cvTex: THREE.DataTexture;
  private readonly patchTex: THREE.DataTexture;
  private readonly solver: LevelSolver;
  private readonly hierarchy: PatchHierarchy;
  private readonly mask: Uint8Array;
  private readonly everyPatch: Int32Array;
  private fittedRow = -1;
  private drawn: Int32Array = new Int32Array(0);
  private drawnCount = 0;
  private frame = 0;
  /** "hierarchy": cull and level top-down; "flat": every patch one by one (the reference). */
  culling: "hierarchy" | "flat" = "hierarchy";
  /** Draw every patch at one level instead of adaptively (for comparisons). */
  uniformLevel = 0;
  /** Snap edge vertices to shared edge levels; off only to show what cracks look like. */
  stitch = true;

  constructor(private readonly data: SceneData) {
    const g = data.json.ground;
    this.patchCount = g.patchCount;
    this.cvTex = cvTexture(data.frameSlice("ground.cvFrames", 0));
    this.patchTex = patchTexture(data.ints("ground.cvIndex"));
    this.surface = new LimitSurface(this.cvTex, this.patchTex, g.patchCount, g.normalSign,
      g.doubleSided);
    this.solver = new LevelSolver({
      edgeKey: data.ints("ground.edgeKey"),
      edgeShift: data.ints("ground.edgeShift"),
      keyCount: g.keyCount,
    });
    this.hierarchy = new PatchHierarchy(data.frameSlice("ground.bounds", 0),
      data.frameSlice("ground.cones", 0));
    this.mask = new Uint8Array(g.patchCount);
    this.everyPatch = Int32Array.from({ length: g.patchCount }, (_, p) => p);
  }

  /** Free the ground's textures and draws (before loading another scene). */
  dispose(): void {
    this.surface.dispose();
    this.cvTex.dispose();
    this.patchTex.dispose();
  }

  private rowIndex(frame: number): number {
    return this.data.json.ground.animated ? frame : 0;
  }

  /** Show frame index `frame`: an animated ground re-uploads only its control vertices. */
  setFrame(frame: number): void {
    this.frame = this.rowIndex(frame);
    if (this.data.json.ground.animated) updateCvTexture(this.cvTex, this.data.frameSlice("ground.cvFrames", frame));
  }

  /** How many drawn patches use each grid level, and patch edges each edge level. */
  levelHistogram(): { grid: Record<number, number>; edge: Record<number, number> } {
    const grid: Record<number, number> = {}, edge: Record<number, number> = {};
    const { tessLevel, edgeLevel } = this.solver;
    for (let i = 0; i < this.drawnCount; i++) {
      const p = this.drawn[i];
      grid[tessLevel[p]] = (grid[tessLevel[p]] ?? 0) + 1;
      for (let e = 4 * p; e < 4 * p + 4; e++) edge[edgeLevel[e]] = (edge[edgeLevel[e]] ?? 0) + 1;
    }
    return { grid, edge };
  }

  /** What the last view drew, sorted by patch: (patch, grid level, 4 edge levels) each. */
  drawnLevels(): number[] {
    const { tessLevel, edgeLevel } = this.solver;
    const patches = Array.from(this.drawn.subarray(0, this.drawnCount)).sort((a, b) => a - b);
    return patches.flatMap((p) => [p, tessLevel[p], ...edgeLevel.subarray(4 * p, 4 * p + 4)]);
  }

  /** Cull and choose levels for `camera` at `errorPx`, then regroup the draws. */
  view(camera: THREE.PerspectiveCamera, viewportHeight: number, errorPx: number): GroundStats {
    const start = performance.now();
    const bounds = this.data.frameSlice("ground.bounds", this.frame);
    const cones = this.data.frameSlice("ground.cones", this.frame);
    const curvature = this.data.frameSlice("ground.curvature", this.frame);
    const view: HierarchyView = {
      eye: camera.getWorldPosition(new THREE.Vector3()),
      forward: camera.getWorldDirection(new THREE.Vector3()),
      planes: frustumPlanes(camera),
      focal: viewportHeight / 2 / Math.tan(THREE.MathUtils.degToRad(camera.fov) / 2),
      near: camera.near,
      errorPx,
    };
    const h = this.hierarchy;
    if (this.fittedRow !== this.frame) {
      h.refit(bounds, cones, curvature);
      this.fittedRow = this.frame;
    }
    let counts: CullCounts, visibleCount: number;
    if (this.culling === "flat") {
      counts = cullPatches(bounds, cones, view.eye, view.planes, this.mask);
      visibleCount = patchNeeds(curvature, bounds, this.mask, view, h.visible, h.need);
    } else {
      counts = h.cull(view);
      visibleCount = h.visibleCount;
    }
    const need = this.solver.stitch(h.visible, visibleCount, h.need);
    const levelsMs = performance.now() - start;
    const { tessLevel, edgeLevel } = this.solver;
    let drawn = counts;
    let list = h.visible, listed = visibleCount;
    if (this.uniformLevel > 0 || !this.stitch) {
      if (this.uniformLevel > 0) {
        list = this.everyPatch;
        listed = this.patchCount;
        drawn = { visible: this.patchCount, outsideFrustum: 0, backFacing: 0 };
      }
      for (let i = 0; i < listed; i++) {
        const p = list[i];
        if (this.uniformLevel > 0) tessLevel[p] = this.uniformLevel;
        for (let e = 4 * p; e < 4 * p + 4; e++) edgeLevel[e] = tessLevel[p];
      }
    }
    const triangles = this.surface.update(list, listed, tessLevel, edgeLevel);
    this.drawn = list;
    this.drawnCount = listed;
    const cpuMs = performance.now() - start;
    return {
      ...drawn,
      levelsMs,
      patchesTotal: this.patchCount,
      triangles,
      uniformLevel: need,
      uniformTriangles: 2 * need * need * this.patchCount,
      cpuMs,
      nodesVisited: this.culling === "flat" ? 0 : h.nodesVisited,
    };
  }
}
