// Scene data exported by palooza.viewer.scene: a JSON description plus one binary
// file of little-endian arrays, fetched from the local server.

type Dtype = "f4" | "i4";

interface ArraySpec {
  offset: number;
  dtype: Dtype;
  shape: number[];
}

export interface ShapeSpec {
  path: string;
  kind: "mesh" | "sphere" | "cube" | "capsule" | "cylinder" | "cone";
  /** Mesh: array names of local points and triangle indices; primitives: sizes. */
  points?: string;
  triangles?: string;
  radius?: number;
  height?: number;
  size?: number;
  axis?: "X" | "Y" | "Z";
  color: [number, number, number];
  opacity: number;
  /** Array name of (frames, 16) local-to-world matrices, USD row-vector order. */
  matrices: string;
}

export interface ContactSpec {
  name: string;
  /** Array names: (frames, 3) contact point, (frames, 3) closest limit-surface point, (frames,) gap. */
  point: string;
  surface: string;
  gap: string;
}

export interface SceneJson {
  name: string;
  upAxis: "Y" | "Z";
  frames: number[];
  timeCodesPerSecond: number;
  bounds: { min: number[]; max: number[] };
  ground: {
    path: string;
    patchCount: number;
    cvCount: number;
    keyCount: number;
    normalSign: number;
    /** True when cvFrames, patchBounds, patchCones and patchCurvature have one entry per frame. */
    animated: boolean;
  };
  shapes: ShapeSpec[];
  contacts: ContactSpec[];
  arrays: Record<string, ArraySpec>;
}

export interface SceneData {
  json: SceneJson;
  floats(name: string): Float32Array;
  ints(name: string): Int32Array;
  /** Row `frame` of an array whose first axis is the frame (or the only row). */
  frameSlice(name: string, frame: number): Float32Array;
}

export async function loadScene(base = "scene"): Promise<SceneData> {
  const json = (await (await fetch(`${base}/scene.json`)).json()) as SceneJson;
  const buffer = await (await fetch(`${base}/scene.bin`)).arrayBuffer();
  const cache = new Map<string, Float32Array | Int32Array>();
  const array = (name: string) => {
    let a = cache.get(name);
    if (a) return a;
    const spec = json.arrays[name];
    if (!spec) throw new Error(`scene has no array ${name}`);
    const count = spec.shape.reduce((x, y) => x * y, 1);
    a = spec.dtype === "f4" ? new Float32Array(buffer, spec.offset, count) : new Int32Array(buffer, spec.offset, count);
    cache.set(name, a);
    return a;
  };
  const floats = (name: string) => array(name) as Float32Array;
  const ints = (name: string) => array(name) as Int32Array;
  const frameSlice = (name: string, frame: number) => {
    const spec = json.arrays[name];
    const rows = spec.shape[0];
    const row = spec.shape.slice(1).reduce((x, y) => x * y, 1);
    const k = Math.min(Math.max(frame, 0), rows - 1);
    return floats(name).subarray(k * row, (k + 1) * row);
  };
  return { json, floats, ints, frameSlice };
}
