// Contact display: each contact point (ball bottom, feet) joined to its closest point
// on the limit surface by a segment coloured by the gap; the frame's largest gap.
import * as THREE from "three";
import type { SceneData } from "../sceneData";

/** Colour of a gap: green in contact, through yellow, red at `scale` or more. */
export function gapColor(gap: number, scale: number): THREE.Color {
  const x = Math.min(Math.abs(gap) / scale, 1);
  return new THREE.Color().setHSL((1 - x) / 3, 0.85, 0.5);
}

export class Contacts {
  readonly group = new THREE.Group();
  private readonly markers: { line: THREE.Line; dot: THREE.Mesh }[] = [];
  readonly scale: number;

  constructor(private readonly data: SceneData) {
    const { min, max } = data.json.bounds;
    const diagonal = Math.hypot(max[0] - min[0], max[1] - min[1], max[2] - min[2]);
    this.scale = 0.01 * diagonal;
    for (let i = 0; i < data.json.contacts.length; i++) {
      const geometry = new THREE.BufferGeometry();
      geometry.setAttribute("position", new THREE.BufferAttribute(new Float32Array(6), 3));
      const line = new THREE.Line(geometry, new THREE.LineBasicMaterial({ depthTest: false }));
      const dot = new THREE.Mesh(new THREE.SphereGeometry(0.004 * diagonal, 12, 8),
        new THREE.MeshBasicMaterial({ depthTest: false }));
      line.renderOrder = dot.renderOrder = 10;
      line.frustumCulled = false;
      this.group.add(line, dot);
      this.markers.push({ line, dot });
    }
  }

  /** Update the markers for frame index `frame`; returns each contact's gap. */
  setFrame(frame: number): { name: string; gap: number }[] {
    return this.data.json.contacts.map((c, i) => {
      const { line, dot } = this.markers[i];
      const p = this.data.frameSlice(c.point, frame), s = this.data.frameSlice(c.surface, frame);
      const gap = this.data.frameSlice(c.gap, frame)[0];
      const positions = line.geometry.getAttribute("position") as THREE.BufferAttribute;
      positions.set([...p, ...s]);
      positions.needsUpdate = true;
      const color = gapColor(gap, this.scale);
      (line.material as THREE.LineBasicMaterial).color.copy(color);
      (dot.material as THREE.MeshBasicMaterial).color.copy(color);
      dot.position.set(s[0], s[1], s[2]);
      return { name: c.name, gap };
    });
  }
}
