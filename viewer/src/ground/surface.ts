// The ground's limit surface as instanced patch grids: one draw per grid resolution
// in use, per-instance patch index and edge levels, positions evaluated on the GPU.
import * as THREE from "three";
import { MAX_LEVEL } from "./lod";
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

interface Bucket {
  mesh: THREE.Mesh<THREE.InstancedBufferGeometry, THREE.ShaderMaterial>;
  patchIndex: THREE.InstancedBufferAttribute;
  edgeLevels: THREE.InstancedBufferAttribute;
}

/** All patch draws of the ground; `update` regroups the visible patches by level. */
export class LimitSurface {
  readonly group = new THREE.Group();
  private readonly buckets = new Map<number, Bucket>();
  private readonly byLevel: (Bucket | undefined)[] = [];
  private readonly uniforms: Record<string, THREE.IUniform>;
  private readonly counts = new Int32Array(MAX_LEVEL + 1);

  /** The side of the patch triangles drawn: their front is dP/ds x dP/dt, the mesh's front
   * for rightHanded orientation, its back for leftHanded; both for a doubleSided mesh. */
  private readonly side: THREE.Side;

  constructor(cvTexture: THREE.DataTexture, patchTexture: THREE.DataTexture,
    private readonly patchCount: number, normalSign: number, doubleSided: boolean) {
    this.side = doubleSided ? THREE.DoubleSide : normalSign < 0 ? THREE.BackSide : THREE.FrontSide;
    this.uniforms = {
      cvTexture: { value: cvTexture },
      patchTexture: { value: patchTexture },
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
    const geometry = gridGeometry(n);
    const patchIndex = new THREE.InstancedBufferAttribute(new Float32Array(this.patchCount), 1);
    const edgeLevels = new THREE.InstancedBufferAttribute(new Float32Array(4 * this.patchCount), 4);
    patchIndex.setUsage(THREE.DynamicDrawUsage);
    edgeLevels.setUsage(THREE.DynamicDrawUsage);
    geometry.setAttribute("patchIndex", patchIndex);
    geometry.setAttribute("edgeLevels", edgeLevels);
    const material = new THREE.ShaderMaterial({
      glslVersion: THREE.GLSL3,
      vertexShader: surfaceVertexShader,
      fragmentShader: surfaceFragmentShader,
      uniforms: { ...this.uniforms, tessLevel: { value: n } },
      side: this.side,
    });
    const mesh = new THREE.Mesh(geometry, material);
    mesh.frustumCulled = false;
    this.group.add(mesh);
    b = { mesh, patchIndex, edgeLevels };
    this.buckets.set(n, b);
    this.byLevel[n] = b;
    return b;
  }

  /** Free the GPU buffers and programs of every draw. */
  dispose(): void {
    for (const b of this.buckets.values()) {
      b.mesh.geometry.dispose();
      b.mesh.material.dispose();
    }
  }

  /** Draw the `count` patches listed in `visible`, each p at tessLevel[p]; returns
   * triangles drawn. */
  update(visible: Int32Array, count: number, tessLevel: Int32Array, edgeLevel: Int32Array): number {
    const counts = this.counts;
    counts.fill(0);
    for (const b of this.buckets.values()) b.mesh.visible = false;
    let triangles = 0;
    for (let i = 0; i < count; i++) {
      const p = visible[i];
      const n = tessLevel[p];
      const b = this.byLevel[n] ?? this.bucket(n);
      const slot = counts[n]++;
      (b.patchIndex.array as Float32Array)[slot] = p;
      const levels = b.edgeLevels.array as Float32Array;
      for (let e = 0; e < 4; e++) levels[4 * slot + e] = edgeLevel[4 * p + e];
      triangles += 2 * n * n;
    }
    for (const [n, b] of this.buckets) {
      const count = counts[n];
      b.mesh.visible = count > 0;
      b.mesh.geometry.instanceCount = count;
      if (count) {
        b.patchIndex.clearUpdateRanges();
        b.patchIndex.addUpdateRange(0, count);
        b.patchIndex.needsUpdate = true;
        b.edgeLevels.clearUpdateRanges();
        b.edgeLevels.addUpdateRange(0, 4 * count);
        b.edgeLevels.needsUpdate = true;
      }
    }
    return triangles;
  }
}
