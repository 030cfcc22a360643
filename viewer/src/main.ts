// palooza's viewer page: loads the exported shot, draws the ground's limit surface
// with the actors and contact markers, looks through the orbit camera or the shot's
// cameras, reloads the shot when it changes on disk, and exposes `window.palooza`.
import * as THREE from "three";
import { OrbitControls } from "three/examples/jsm/controls/OrbitControls.js";
import { evaluateGrid, evaluateLevels, type GridQuery } from "./ground/feedback";
import { Ground } from "./ground/ground";
import type { Shading } from "./ground/surface";
import { loadScene, sceneVersion, type SceneData } from "./sceneData";
import { Actors } from "./shot/actors";
import { Contacts, gapColor } from "./shot/contact";
import { Standin, type StandinMode } from "./shot/standin";
import { addChoice, addNumber, addToggle, showContacts, showStats, timeline } from "./ui/panels";

interface Display {
  shading?: Shading;
  standin?: StandinMode;
  actors?: boolean;
  contacts?: boolean;
  background?: [number, number, number];
  surfaceColor?: [number, number, number];
  panels?: boolean;
}

const byId = (id: string) => document.getElementById(id)!;

/** What one loaded scene draws; rebuilt when the shot is reloaded. */
interface Shot {
  data: SceneData;
  ground: Ground;
  standin: Standin;
  actors: Actors;
  contacts: Contacts;
}

function buildShot(data: SceneData, scene: THREE.Scene, lightDirection: THREE.Vector3): Shot {
  const shot = { data, ground: new Ground(data), standin: new Standin(data), actors: new Actors(data),
    contacts: new Contacts(data) };
  shot.ground.surface.lightDirection = lightDirection;
  scene.add(shot.ground.surface.group, shot.standin.group, shot.actors.group, shot.contacts.group);
  return shot;
}

function disposeShot(shot: Shot, scene: THREE.Scene): void {
  shot.ground.dispose();
  for (const group of [shot.standin.group, shot.actors.group, shot.contacts.group]) {
    group.traverse((o) => {
      const m = o as THREE.Mesh;
      m.geometry?.dispose();
      for (const material of [m.material ?? []].flat()) {
        (material as THREE.MeshBasicMaterial).map?.dispose();
        material.dispose();
      }
    });
  }
  scene.remove(shot.ground.surface.group, shot.standin.group, shot.actors.group, shot.contacts.group);
}

/** Keys of a time line: left/right a frame (Shift: ten), Home/End, Space plays. */
function frameKey(event: KeyboardEvent, index: number, last: number): number | "play" | null {
  const step = event.shiftKey ? 10 : 1;
  switch (event.key) {
    case "ArrowRight": return Math.min(index + step, last);
    case "ArrowLeft": return Math.max(index - step, 0);
    case "Home": return 0;
    case "End": return last;
    case " ": return "play";
    default: return null;
  }
}

async function main() {
  const first = await loadScene();
  let json = first.json;
  const canvas = byId("view") as HTMLCanvasElement;
  const renderer = new THREE.WebGLRenderer({ canvas, antialias: false, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio);
  const gl = renderer.getContext();

  const scene = new THREE.Scene();
  scene.background = new THREE.Color(0xe8edf2);
  const up = json.upAxis === "Z" ? new THREE.Vector3(0, 0, 1) : new THREE.Vector3(0, 1, 0);
  const min = new THREE.Vector3(...json.bounds.min), max = new THREE.Vector3(...json.bounds.max);
  const centre = min.clone().add(max).multiplyScalar(0.5);
  const diagonal = max.distanceTo(min);
  const camera = new THREE.PerspectiveCamera(45, 1, diagonal * 1e-3, diagonal * 20);
  camera.up.copy(up);
  const controls = new OrbitControls(camera, canvas);
  const side = new THREE.Vector3(1, 0, 0);
  camera.position.copy(centre).addScaledVector(up, 0.45 * diagonal).addScaledVector(side.cross(up).negate(), 0.55 * diagonal);
  controls.target.copy(centre);
  controls.update();

  const light = new THREE.DirectionalLight(0xffffff, 2.2);
  light.position.copy(up).multiplyScalar(2).add(new THREE.Vector3(1, 1, 1));
  scene.add(light, new THREE.HemisphereLight(0xffffff, 0x444444, 1.2));

  let shot = buildShot(first, scene, light.position);

  const stats = {
    frameMs: 0, patchesTotal: shot.ground.patchCount, patchesDrawn: 0, patchesCulled: 0, triangles: 0,
    culledFrustum: 0, culledBack: 0, cpuMs: 0, uniformLevel: 0, uniformTriangles: 0, maxGap: 0,
    reloads: 0, nodesVisited: 0, ranges: 0,
  };
  let errorPx = 1;
  let frameIndex = 0;
  /** -1: the orbit camera; else the index of the shot camera looked through. */
  let view = -1;
  const orbit = { position: new THREE.Vector3(), target: new THREE.Vector3(), fov: camera.fov };
  const scratch = new THREE.Vector3();
  /** Put the camera where the chosen shot camera is on the current frame. */
  const placeCamera = () => {
    if (view < 0) return;
    const spec = json.cameras[view];
    new THREE.Matrix4().fromArray(shot.data.frameSlice(spec.matrices, frameIndex))
      .decompose(camera.position, camera.quaternion, scratch);
    camera.fov = shot.data.frameSlice(spec.fov, frameIndex)[0];
    camera.updateProjectionMatrix();
  };
  const setView = (i: number) => {
    if (i === view) return;
    if (view < 0) {
      orbit.position.copy(camera.position);
      orbit.target.copy(controls.target);
      orbit.fov = camera.fov;
    }
    view = i >= 0 && i < json.cameras.length ? i : -1;
    controls.enabled = view < 0;
    if (view < 0) {
      camera.position.copy(orbit.position);
      camera.fov = orbit.fov;
      camera.updateProjectionMatrix();
      controls.target.copy(orbit.target);
      controls.update();
    } else {
      placeCamera();
    }
    cameraMenu.value = String(view + 1);
    requestRender();
  };
  let gaps: { name: string; gap: number }[] = [];
  const pixel = new Uint8Array(4);
  const colorCss = (g: number) => `#${gapColor(g, shot.contacts.scale).getHexString()}`;

  const resize = () => {
    const w = canvas.clientWidth, h = canvas.clientHeight;
    renderer.setSize(w, h, false);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
  };

  /** Cull, choose levels and draw one frame now; waits for the GPU to finish it. */
  const renderNow = () => {
    const start = performance.now();
    camera.updateMatrixWorld();
    const g = shot.ground.view(camera, renderer.getDrawingBufferSize(new THREE.Vector2()).y, errorPx);
    renderer.render(scene, camera);
    gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, pixel);
    Object.assign(stats, {
      frameMs: performance.now() - start,
      patchesDrawn: g.visible,
      patchesCulled: g.outsideFrustum + g.backFacing,
      triangles: g.triangles,
      culledFrustum: g.outsideFrustum,
      culledBack: g.backFacing,
      cpuMs: g.cpuMs,
      uniformLevel: g.uniformLevel,
      uniformTriangles: g.uniformTriangles,
      nodesVisited: g.nodesVisited,
      ranges: g.ranges,
    });
    showStats(byId("stats"), { ...g, frameMs: stats.frameMs });
    return { ...stats };
  };
  let pending = false;
  const requestRender = () => {
    if (pending) return;
    pending = true;
    requestAnimationFrame(() => {
      pending = false;
      renderNow();
    });
  };

  const setFrameIndex = (i: number) => {
    frameIndex = Math.min(Math.max(i, 0), json.frames.length - 1);
    shot.ground.setFrame(frameIndex);
    shot.standin.setFrame(frameIndex);
    shot.actors.setFrame(frameIndex);
    gaps = shot.contacts.setFrame(frameIndex);
    stats.maxGap = gaps.reduce((m, g) => Math.max(m, Math.abs(g.gap)), 0);
    showContacts(byId("contact"), gaps, colorCss);
    scrub.set(frameIndex);
    placeCamera();
    requestRender();
  };
  let scrub = timeline(byId("timeline"), json.frames, json.timeCodesPerSecond, setFrameIndex);
  let playing = false;
  const panel = byId("controls");
  const cameraMenu = addChoice(panel, "camera", [], (i) => setView(i - 1));
  const fillCameraMenu = () => {
    cameraMenu.replaceChildren(new Option("orbit", "0"),
      ...json.cameras.map((c, i) => new Option(c.path, String(i + 1))));
    cameraMenu.value = String(view + 1);
  };
  fillCameraMenu();
  const display: Display = { standin: "wire", shading: "lit" };
  addToggle(panel, "stand-in wireframe", true, (v) => setDisplay({ standin: v ? "wire" : "off" }));
  addToggle(panel, "show levels", false, (v) => setDisplay({ shading: v ? "levels" : "lit" }));
  addNumber(panel, "error px", errorPx, (v) => { errorPx = v; requestRender(); });
  const reloadButton = document.createElement("button");
  reloadButton.textContent = "reload";
  reloadButton.title = "Load the shot again from disk, keeping the camera and frame";
  reloadButton.addEventListener("click", () => { void reload(); });
  panel.append(reloadButton);

  /** Apply display settings (kept across reloads) and draw. */
  const applyDisplay = (d: Display) => {
    const { ground, standin, actors, contacts } = shot;
    if (d.shading) ground.surface.shading = d.shading;
    if (d.standin) standin.mode = d.standin;
    if (d.actors !== undefined) actors.group.visible = d.actors;
    if (d.contacts !== undefined) contacts.group.visible = d.contacts;
    if (d.surfaceColor) ground.surface.color = new THREE.Color(...d.surfaceColor);
  };
  const setDisplay = (d: Display) => {
    Object.assign(display, d);
    applyDisplay(d);
    if (d.background) scene.background = new THREE.Color(...d.background);
    if (d.panels !== undefined) {
      for (const id of ["stats", "contact", "controls", "timeline"]) byId(id).style.display = d.panels ? "" : "none";
    }
    return renderNow();
  };

  /** Load the scene again from the server, keeping the camera, the view and the frame
   * (the nearest time code in the new range). */
  let loaded = -1;
  const reload = async () => {
    const version = await sceneVersion();
    const data = await loadScene();
    const time = json.frames[frameIndex];
    if (playing) playing = scrub.toggle();
    disposeShot(shot, scene);
    json = data.json;
    shot = buildShot(data, scene, light.position);
    applyDisplay(display);
    const chosen = view >= 0 ? json.cameras.findIndex((c) => c.path === cameraMenu.selectedOptions[0]?.text) : -1;
    view = -1;
    fillCameraMenu();
    if (chosen >= 0) setView(chosen);
    controls.enabled = view < 0;
    stats.patchesTotal = shot.ground.patchCount;
    scrub = timeline(byId("timeline"), json.frames, json.timeCodesPerSecond, setFrameIndex);
    setFrameIndex(nearestFrame(time));
    loaded = version?.version ?? loaded;
    reloadButton.textContent = "reload";
    stats.reloads++;
    return renderNow();
  };
  const nearestFrame = (f: number) => {
    let best = 0;
    json.frames.forEach((t, i) => { if (Math.abs(t - f) < Math.abs(json.frames[best] - f)) best = i; });
    return best;
  };
  /** Poll the server for a re-exported shot: reload if it says so, else flag the button. */
  const watch = async () => {
    try {
      const v = await sceneVersion();
      if (v && loaded < 0) loaded = v.version;
      if (v && v.version !== loaded) {
        if (v.auto) await reload();
        else reloadButton.textContent = "reload (shot changed)";
      }
    } catch {
      // The server has stopped; the page keeps showing what it has.
    }
    window.setTimeout(watch, 1000);
  };

  window.addEventListener("keydown", (event) => {
    if (event.target instanceof HTMLInputElement || event.target instanceof HTMLSelectElement) return;
    const key = frameKey(event, frameIndex, json.frames.length - 1);
    if (key === null) return;
    event.preventDefault();
    if (key === "play") playing = scrub.toggle();
    else setFrameIndex(key);
  });

  const api = {
    ready: false,
    stats,
    get gaps() { return gaps; },
    get scene() { return json; },
    /** The time code shown, whether it plays, and the camera looked through. */
    get frame() { return json.frames[frameIndex]; },
    get playing() { return playing; },
    get view() { return view < 0 ? "orbit" : json.cameras[view].path; },
    get cameraState() {
      return { position: camera.position.toArray(), quaternion: camera.quaternion.toArray(), fov: camera.fov };
    },
    reload,
    setCamera(eye: number[], target: number[]) {
      setView(-1);
      camera.position.set(eye[0], eye[1], eye[2]);
      controls.target.set(target[0], target[1], target[2]);
      controls.update();
      return renderNow();
    },
    /** Show the frame nearest time code `f`. */
    setFrame(f: number) {
      setFrameIndex(nearestFrame(f));
      return renderNow();
    },
    setErrorPx(px: number) { errorPx = px; return renderNow(); },
    setUniformLevel(n: number) { shot.ground.uniformLevel = n; return renderNow(); },
    setStitching(on: boolean) { shot.ground.stitch = on; return renderNow(); },
    setDisplay,
    renderNow,
    levelHistogram: () => shot.ground.levelHistogram(),
    /** Cull top-down ("hierarchy", the default) or every patch one by one ("flat"). */
    setCulling(mode: "hierarchy" | "flat") { shot.ground.culling = mode; return renderNow(); },
    drawnLevels: () => shot.ground.drawnLevels(),
    /** Mean milliseconds and frames per second over `frames` synchronous frames. */
    benchmark(frames: number) {
      const start = performance.now();
      for (let i = 0; i < frames; i++) renderNow();
      const ms = (performance.now() - start) / frames;
      return { msPerFrame: ms, fps: 1000 / ms };
    },
    /** Per-frame CPU work over `runs` updates: culling and levels, and with handing the ranges to the draws. */
    cpuBenchmark(runs: number) {
      const height = renderer.getDrawingBufferSize(new THREE.Vector2()).y;
      const levels: number[] = [], all: number[] = [];
      for (let i = 0; i < runs; i++) {
        const g = shot.ground.view(camera, height, errorPx);
        levels.push(g.levelsMs);
        all.push(g.cpuMs);
      }
      const mean = (a: number[]) => a.reduce((x, y) => x + y, 0) / a.length;
      const median = (a: number[]) => [...a].sort((x, y) => x - y)[a.length >> 1];
      return { levelsMeanMs: mean(levels), levelsMedianMs: median(levels), meanMs: mean(all), medianMs: median(all) };
    },
    /** The shader's levels of `patches` for the last view, read back through transform
     * feedback, beside lod.ts's levels and bound (test mode): 5 numbers per patch each. */
    evaluateLevels(patches: number[]) {
      const q = shot.ground.levelQuery(patches);
      const gpu = evaluateLevels(q.levelTexels, q.keyTexels, q.slots, q.uniforms);
      return { gpu: Array.from(gpu), cpu: q.cpu, bound: q.bound };
    },
    /** Transform-feedback readback of the shader's surface at grid vertices (test mode). */
    evaluateGrid(q: GridQuery) {
      const { data } = shot;
      return Array.from(evaluateGrid(data.frameSlice("ground.cvFrames", frameIndex), data.ints("ground.cvIndex"), q));
    },
  };
  (window as unknown as { palooza: typeof api }).palooza = api;
  window.addEventListener("resize", () => { resize(); requestRender(); });
  controls.addEventListener("change", requestRender);
  resize();
  setFrameIndex(0);
  renderNow();
  api.ready = true;
  void watch();
}

main().catch((err) => {
  document.body.textContent = `palooza view failed: ${err}`;
  (window as unknown as { paloozaError: string }).paloozaError = String(err);
});
