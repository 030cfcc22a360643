// Scene data exported by palooza.apps.viewer.scene: scene.json (typed by SceneJson) plus one
// binary file of little-endian arrays, fetched from the local server. The names and
// types come from sceneSchema.ts, generated from palooza.apps.viewer.schema.
import type { ArrayName, Dtype, FloatArray, FrameArray, IntArray, SceneJson } from "./sceneSchema";

export interface SceneData {
  json: SceneJson;
  floats(name: FloatArray): Float32Array;
  ints(name: IntArray): Int32Array;
  /** Row `frame` of an array whose first axis is the frame (or the only row). */
  frameSlice(name: FrameArray, frame: number): Float32Array;
}

export async function loadScene(base = "scene"): Promise<SceneData> {
  const get = async (name: string) => {
    const response = await fetch(`${base}/${name}`, { cache: "no-store" });
    if (!response.ok) throw new Error(`${base}/${name}: ${response.status} ${response.statusText}`);
    return response;
  };
  const json = (await (await get("scene.json")).json()) as SceneJson;
  const buffer = await (await get("scene.bin")).arrayBuffer();
  const cache = new Map<string, Float32Array | Int32Array>();
  const array = (name: ArrayName, dtype: Dtype) => {
    let a = cache.get(name);
    if (a) return a;
    const spec = json.arrays[name];
    if (!spec) throw new Error(`scene has no array ${name}`);
    if (spec.dtype !== dtype) throw new Error(`scene array ${name} is ${spec.dtype}, not ${dtype}`);
    const count = spec.shape.reduce((x, y) => x * y, 1);
    a = spec.dtype === "f4" ? new Float32Array(buffer, spec.offset, count) : new Int32Array(buffer, spec.offset, count);
    cache.set(name, a);
    return a;
  };
  const floats = (name: FloatArray) => array(name, "f4") as Float32Array;
  const ints = (name: IntArray) => array(name, "i4") as Int32Array;
  const frameSlice = (name: FrameArray, frame: number) => {
    const spec = json.arrays[name];
    const rows = spec.shape[0];
    const row = spec.shape.slice(1).reduce((x, y) => x * y, 1);
    const k = Math.min(Math.max(frame, 0), rows - 1);
    return floats(name).subarray(k * row, (k + 1) * row);
  };
  return { json, floats, ints, frameSlice };
}

/** What the server says of the shot on disk: a version that changes when it is
 * re-exported, and whether the page should reload by itself (`palooza view --watch`). */
export interface SceneVersion {
  version: number;
  auto: boolean;
}

export async function sceneVersion(base = "scene"): Promise<SceneVersion | null> {
  const response = await fetch(`${base}/version.json`, { cache: "no-store" });
  return response.ok ? ((await response.json()) as SceneVersion) : null;
}
