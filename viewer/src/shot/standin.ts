// The ground's polygon stand-in (its control mesh): a wireframe by default, or solid
// to compare heights with the limit surface.
import * as THREE from "three";
import type { SceneData } from "../sceneData";

export type StandinMode = "wire" | "solid" | "off";

export class Standin {
  readonly group = new THREE.Group();
  private readonly positions: THREE.BufferAttribute;
  private readonly wire: THREE.LineSegments;
  private readonly solid: THREE.Mesh;

  constructor(private readonly data: SceneData) {
    this.positions = new THREE.BufferAttribute(new Float32Array(data.frameSlice("standin.points", 0)), 3);
    const lines = new THREE.BufferGeometry();
    lines.setAttribute("position", this.positions);
    lines.setIndex(new THREE.BufferAttribute(new Uint32Array(data.ints("standin.edges")), 1));
    this.wire = new THREE.LineSegments(lines, new THREE.LineBasicMaterial({ color: 0x20242a }));
    const faces = new THREE.BufferGeometry();
    faces.setAttribute("position", this.positions);
    faces.setIndex(new THREE.BufferAttribute(new Uint32Array(data.ints("standin.triangles")), 1));
    this.solid = new THREE.Mesh(faces, new THREE.MeshBasicMaterial({ color: 0xd04040, side: THREE.DoubleSide }));
    for (const o of [this.wire, this.solid]) o.frustumCulled = false;
    this.group.add(this.wire, this.solid);
    this.mode = "wire";
  }

  set mode(mode: StandinMode) {
    this.wire.visible = mode === "wire";
    this.solid.visible = mode === "solid";
  }

  get mode(): StandinMode {
    return this.wire.visible ? "wire" : this.solid.visible ? "solid" : "off";
  }

  setFrame(frame: number): void {
    if (this.data.json.arrays["standin.points"].shape[0] < 2) return;
    (this.positions.array as Float32Array).set(this.data.frameSlice("standin.points", frame));
    this.positions.needsUpdate = true;
  }
}
