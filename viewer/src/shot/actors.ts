// The shot's animated prims (ball, character stand-in) as three.js objects whose
// world matrices follow the stage, frame by frame.
import * as THREE from "three";
import type { SceneData } from "../sceneData";
import type { ShapeSpec } from "../sceneSchema";

const AXIS_ROTATION: Record<string, THREE.Euler> = {
  X: new THREE.Euler(0, 0, -Math.PI / 2),
  Y: new THREE.Euler(0, 0, 0),
  Z: new THREE.Euler(Math.PI / 2, 0, 0),
};

/** three.js geometry of a USD gprim in its local space (three's primitives are Y-aligned). */
function shapeGeometry(data: SceneData, s: ShapeSpec): THREE.BufferGeometry {
  let g: THREE.BufferGeometry;
  switch (s.kind) {
    case "mesh":
      g = new THREE.BufferGeometry();
      g.setAttribute("position", new THREE.BufferAttribute(data.floats(s.points!), 3));
      g.setIndex(new THREE.BufferAttribute(new Uint32Array(data.ints(s.triangles!)), 1));
      g.computeVertexNormals();
      return g;
    case "sphere":
      return new THREE.SphereGeometry(s.radius, 48, 24);
    case "cube":
      return new THREE.BoxGeometry(s.size, s.size, s.size);
    case "capsule":
      g = new THREE.CapsuleGeometry(s.radius, s.height, 8, 24);
      break;
    case "cylinder":
      g = new THREE.CylinderGeometry(s.radius, s.radius, s.height, 32);
      break;
    case "cone":
      g = new THREE.ConeGeometry(s.radius, s.height, 32);
      break;
  }
  g.applyMatrix4(new THREE.Matrix4().makeRotationFromEuler(AXIS_ROTATION[s.axis ?? "Y"]));
  return g;
}

/** A sphere's surface striped by longitude, so its rolling is visible. */
function stripedMaterial(color: THREE.Color): THREE.Material {
  const canvas = document.createElement("canvas");
  canvas.width = 64;
  canvas.height = 8;
  const ctx = canvas.getContext("2d")!;
  for (let i = 0; i < 8; i++) {
    ctx.fillStyle = `#${(i % 2 ? color.clone().multiplyScalar(0.55) : color).getHexString()}`;
    ctx.fillRect(i * 8, 0, 8, 8);
  }
  return new THREE.MeshLambertMaterial({ map: new THREE.CanvasTexture(canvas) });
}

export class Actors {
  readonly group = new THREE.Group();
  private readonly objects: { spec: ShapeSpec; object: THREE.Mesh }[] = [];

  constructor(private readonly data: SceneData) {
    for (const spec of data.json.shapes) {
      const color = new THREE.Color(...spec.color);
      const material = spec.kind === "sphere" ? stripedMaterial(color) : new THREE.MeshLambertMaterial({ color });
      if (spec.opacity < 1) Object.assign(material, { transparent: true, opacity: spec.opacity, depthWrite: false });
      const object = new THREE.Mesh(shapeGeometry(data, spec), material);
      object.matrixAutoUpdate = false;
      object.name = spec.path;
      this.group.add(object);
      this.objects.push({ spec, object });
    }
  }

  setFrame(frame: number): void {
    for (const { spec, object } of this.objects) {
      // USD matrices are row-vector order, which is three.js's column-major storage.
      object.matrix.fromArray(this.data.frameSlice(spec.matrices, frame));
      object.matrixWorldNeedsUpdate = true;
    }
  }
}
