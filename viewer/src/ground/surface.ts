// The ground's limit surface as instanced patch grids: one draw per grid resolution in
// use, each drawing ranges of slots (the hierarchy's order) listed in a small texture;
// levels and positions are computed on the GPU.
import * as THREE from "three";
import { MAX_LEVEL } from "./lod";
import { TEXTURE_WIDTH } from "./patchEval.glsl";
import { floatTexture, texelArray } from "./patchTextures";
import { surfaceFragmentShader, surfaceVertexShader } from "./surface.glsl";

export type Shading = "lit" | "flat" | "levels";
const SHADING_CODE: Record<Shading, number> = { lit: 0, flat: 1, levels: 2 };

/** (n + 1)^2 grid vertices as (i, j), and the 2 n^2 triangles between them. */
function gridGeometry(n: number): THREE.InstancedBufferGeometry {
  const geometry = new THREE.InstancedBufferGeometry();
  const grid = new Float32Array(2 * (n + 1) * (n + 1));
  for (let j = 0, v = 0; j <= n; j++) {
    for (let i = 0; i <= n; i++, v++) grid.set([i, j], 2 * v);
  }
  const index: number[] = [];
  for (let j = 0; j < n; j++) {
    for (let i = 0; i < n; i++) {
      const a = j * (n + 1) + i, b = a + 1, c = a + n + 1, d = c + 1;
      index.push(a, b, d, a, d, c);
    }
  }
  geometry.setAttribute("grid", new THREE.BufferAttribute(grid, 2));
  geometry.setIndex(index);
  return geometry;
}

/**
 * Contiguous ranges of slots to draw, each with the grid it is drawn at (at least the
 * level of each of its patches; the shader collapses the grid to each patch's own).
 * A range that continues the last one at the same grid extends it.
 */
export class DrawRanges {
  count = 0;
  readonly grid: Int32Array;
  readonly first: Int32Array;
  readonly size: Int32Array;

  constructor(capacity: number) {
    this.grid = new Int32Array(Math.max(1, capacity));
    this.first = new Int32Array(Math.max(1, capacity));
    this.size = new Int32Array(Math.max(1, capacity));
  }

  clear(): void {
    this.count = 0;
  }

  add(grid: number, first: number, size: number): void {
    const last = this.count - 1;
    if (last >= 0 && this.grid[last] === grid && this.first[last] + this.size[last] === first) {
      this.size[last] += size;
      return;
    }
    this.grid[this.count] = grid;
    this.first[this.count] = first;
    this.size[this.count++] = size;
  }
}

interface Bucket {
  mesh: THREE.Mesh<THREE.InstancedBufferGeometry, THREE.ShaderMaterial>;
  rangeBase: THREE.IUniform<number>;
  rangeCount: THREE.IUniform<number>;
}

/** The uniforms of the levels' shader (lod.glsl.ts) that follow the camera. */
export interface LevelUniforms {
  eye: THREE.Vector3;
  forward: THREE.Vector3;
  near: number;
  /** focal / (8 errorPx) */
  scale: number;
  stitch: boolean;
  forcedLevel: number;
  /** frustumPlanes(camera) */
  planes: Float32Array;
}

/** All patch draws of the ground; `update` hands each grid its ranges. */
export class LimitSurface {
  readonly group = new THREE.Group();
  private readonly buckets = new Map<number, Bucket>();
  private readonly uniforms: Record<string, THREE.IUniform>;
  private readonly rangeTexture: THREE.DataTexture;
  private readonly instances = new Int32Array(MAX_LEVEL + 1);
  private readonly ranges = new Int32Array(MAX_LEVEL + 1);
  private readonly cursor = new Int32Array(MAX_LEVEL + 1);

  /** The side of the patch triangles drawn: their front is dP/ds x dP/dt, the mesh's front
   * for rightHanded orientation, its back for leftHanded; both for a doubleSided mesh. */
  private readonly side: THREE.Side;

  constructor(textures: { cv: THREE.DataTexture; patch: THREE.DataTexture; level: THREE.DataTexture;
    key: THREE.DataTexture }, patchCount: number, normalSign: number, doubleSided: boolean) {
    this.side = doubleSided ? THREE.DoubleSide : normalSign < 0 ? THREE.BackSide : THREE.FrontSide;
    // At most one range per patch drawn.
    this.rangeTexture = floatTexture(texelArray(patchCount));
    this.uniforms = {
      cvTexture: { value: textures.cv },
      patchTexture: { value: textures.patch },
      levelTexture: { value: textures.level },
      keyTexture: { value: textures.key },
      rangeTexture: { value: this.rangeTexture },
      lodEye: { value: new THREE.Vector3() },
      lodForward: { value: new THREE.Vector3(0, 0, -1) },
      lodNear: { value: 1 },
      lodScale: { value: 1 },
      stitchEdges: { value: 1 },
      forcedLevel: { value: 0 },
      cullPlanes: { value: Array.from({ length: 6 }, () => new THREE.Vector4()) },
      normalSign: { value: normalSign },
      doubleSided: { value: doubleSided ? 1 : 0 },
      shading: { value: 0 },
      baseColor: { value: new THREE.Color(0.55, 0.62, 0.45) },
      lightDir: { value: new THREE.Vector3(0.4, 0.8, 0.45).normalize() },
    };
  }

  set shading(mode: Shading) {
    this.uniforms.shading.value = SHADING_CODE[mode];
  }

  set color(c: THREE.Color) {
    (this.uniforms.baseColor.value as THREE.Color).copy(c);
  }

  set lightDirection(d: THREE.Vector3) {
    (this.uniforms.lightDir.value as THREE.Vector3).copy(d).normalize();
  }

  private bucket(n: number): Bucket {
    let b = this.buckets.get(n);
    if (b) return b;
    const rangeBase = { value: 0 }, rangeCount = { value: 0 };
    const material = new THREE.ShaderMaterial({
      glslVersion: THREE.GLSL3,
      vertexShader: surfaceVertexShader,
      fragmentShader: surfaceFragmentShader,
      uniforms: { ...this.uniforms, tessLevel: { value: n }, rangeBase, rangeCount },
      side: this.side,
    });
    const mesh = new THREE.Mesh(gridGeometry(n), material);
    mesh.frustumCulled = false;
    this.group.add(mesh);
    b = { mesh, rangeBase, rangeCount };
    this.buckets.set(n, b);
    return b;
  }

  /** Free the GPU buffers and programs of every draw. */
  dispose(): void {
    for (const b of this.buckets.values()) {
      b.mesh.geometry.dispose();
      b.mesh.material.dispose();
    }
    this.rangeTexture.dispose();
  }

  /**
   * Draw `ranges` with the levels' uniforms `lod`: the ranges of each grid go to one
   * instanced draw, in a texture of (first instance, first slot) the vertex shader
   * searches. Returns the triangles the draws hold (collapsed ones included).
   */
  update(ranges: DrawRanges, lod: LevelUniforms): number {
    const u = this.uniforms;
    (u.lodEye.value as THREE.Vector3).copy(lod.eye);
    (u.lodForward.value as THREE.Vector3).copy(lod.forward);
    u.lodNear.value = lod.near;
    u.lodScale.value = lod.scale;
    u.stitchEdges.value = lod.stitch ? 1 : 0;
    u.forcedLevel.value = lod.forcedLevel;
    (u.cullPlanes.value as THREE.Vector4[]).forEach((plane, j) => plane.fromArray(lod.planes, 4 * j));
    const { instances, cursor } = this, perGrid = this.ranges;
    instances.fill(0);
    perGrid.fill(0);
    for (let r = 0; r < ranges.count; r++) perGrid[ranges.grid[r]]++;
    for (let n = 0, base = 0; n <= MAX_LEVEL; n++) {
      cursor[n] = base;
      base += perGrid[n];
    }
    const data = this.rangeTexture.image.data as Float32Array;
    for (let r = 0; r < ranges.count; r++) {
      const n = ranges.grid[r], at = 4 * cursor[n]++;
      data[at] = instances[n];
      data[at + 1] = ranges.first[r];
      instances[n] += ranges.size[r];
    }
    const texture = this.rangeTexture;
    texture.clearUpdateRanges();
    for (let row = 0; row * TEXTURE_WIDTH < ranges.count; row++) {
      texture.addUpdateRange(4 * row * TEXTURE_WIDTH, 4 * Math.min(TEXTURE_WIDTH, ranges.count - row * TEXTURE_WIDTH));
    }
    if (ranges.count) texture.needsUpdate = true;
    for (const b of this.buckets.values()) b.mesh.visible = false;
    let triangles = 0;
    for (let n = 1; n <= MAX_LEVEL; n++) {
      if (!instances[n]) continue;
      const b = this.bucket(n);
      b.mesh.visible = true;
      b.mesh.geometry.instanceCount = instances[n];
      b.rangeBase.value = cursor[n] - perGrid[n];
      b.rangeCount.value = perGrid[n];
      triangles += 2 * n * n * instances[n];
    }
    return triangles;
  }
}
