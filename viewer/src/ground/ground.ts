// The ground: its patches' textures, culling and levels tied together; `view` runs the
// per-frame CPU work (culling, then levels) and regroups the draws.
import * as THREE from "three";
import type { SceneData } from "../sceneData";
import { cullPatches, frustumPlanes, type CullCounts } from "./culling";
import { LevelSolver, type LevelView } from "./lod";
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
}

export class Ground {
  readonly surface: LimitSurface;
  readonly patchCount: number;
  private readonly cvTex: THREE.DataTexture;
  private readonly patchTex: THREE.DataTexture;
  private readonly solver: LevelSolver;
  private readonly visible: Uint8Array;
  private frame = 0;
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
    this.visible = new Uint8Array(g.patchCount);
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
    for (let p = 0; p < tessLevel.length; p++) {
      if (!tessLevel[p]) continue;
      grid[tessLevel[p]] = (grid[tessLevel[p]] ?? 0) + 1;
      for (let e = 4 * p; e < 4 * p + 4; e++) edge[edgeLevel[e]] = (edge[edgeLevel[e]] ?? 0) + 1;
    }
    return { grid, edge };
  }

  /** Cull and choose levels for `camera` at `errorPx`, then regroup the draws. */
  view(camera: THREE.PerspectiveCamera, viewportHeight: number, errorPx: number): GroundStats {
    const start = performance.now();
    const bounds = this.data.frameSlice("ground.bounds", this.frame);
    const cones = this.data.frameSlice("ground.cones", this.frame);
    const curvature = this.data.frameSlice("ground.curvature", this.frame);
    const eye = camera.getWorldPosition(new THREE.Vector3());
    const counts = cullPatches(bounds, cones, eye, frustumPlanes(camera), this.visible);
    const view: LevelView = {
      eye,
      forward: camera.getWorldDirection(new THREE.Vector3()),
      focal: viewportHeight / 2 / Math.tan(THREE.MathUtils.degToRad(camera.fov) / 2),
      near: camera.near,
      errorPx,
    };
    const need = this.solver.solve(curvature, bounds, this.visible, view);
    const levelsMs = performance.now() - start;
    const { tessLevel, edgeLevel } = this.solver;
    let drawn = counts;
    if (this.uniformLevel > 0 || !this.stitch) {
      for (let p = 0; p < tessLevel.length; p++) {
        if (this.uniformLevel > 0) tessLevel[p] = this.uniformLevel;
        for (let e = 4 * p; e < 4 * p + 4; e++) edgeLevel[e] = tessLevel[p];
      }
      if (this.uniformLevel > 0) drawn = { visible: this.patchCount, outsideFrustum: 0, backFacing: 0 };
    }
    const triangles = this.surface.update(tessLevel, edgeLevel);
    const cpuMs = performance.now() - start;
    return {
      ...drawn,
      levelsMs,
      patchesTotal: this.patchCount,
      triangles,
      uniformLevel: need,
      uniformTriangles: 2 * need * need * this.patchCount,
      cpuMs,
    };
  }
}
