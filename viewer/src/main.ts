// palooza's viewer page: loads the exported shot, draws the ground's limit surface
// with the actors and contact markers, and exposes `window.palooza` for tests.
import * as THREE from "three";
import { OrbitControls } from "three/examples/jsm/controls/OrbitControls.js";
import { evaluateGrid, type GridQuery } from "./ground/feedback";
import { Ground } from "./ground/ground";
import type { Shading } from "./ground/surface";
import { loadScene } from "./sceneData";
import { Actors } from "./shot/actors";
import { Contacts, gapColor } from "./shot/contact";
import { Standin, type StandinMode } from "./shot/standin";
import { addNumber, addToggle, showContacts, showStats, timeline } from "./ui/panels";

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

async function main() {
  const data = await loadScene();
  const json = data.json;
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

  const ground = new Ground(data);
  ground.surface.lightDirection = light.position;
  const standin = new Standin(data);
  const actors = new Actors(data);
  const contacts = new Contacts(data);
  scene.add(ground.surface.group, standin.group, actors.group, contacts.group);

  const stats = {
    frameMs: 0, patchesTotal: ground.patchCount, patchesDrawn: 0, patchesCulled: 0, triangles: 0,
    culledFrustum: 0, culledBack: 0, cpuMs: 0, uniformLevel: 0, uniformTriangles: 0, maxGap: 0,
  };
  let errorPx = 1;
  let frameIndex = 0;
  let gaps: { name: string; gap: number }[] = [];
  const pixel = new Uint8Array(4);
  const colorCss = (g: number) => `#${gapColor(g, contacts.scale).getHexString()}`;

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
    const g = ground.view(camera, renderer.getDrawingBufferSize(new THREE.Vector2()).y, errorPx);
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
    ground.setFrame(frameIndex);
    standin.setFrame(frameIndex);
    actors.setFrame(frameIndex);
    gaps = contacts.setFrame(frameIndex);
    stats.maxGap = gaps.reduce((m, g) => Math.max(m, Math.abs(g.gap)), 0);
    showContacts(byId("contact"), gaps, colorCss);
    scrub.set(frameIndex);
    requestRender();
  };
  const scrub = timeline(byId("timeline"), json.frames, json.timeCodesPerSecond, setFrameIndex);
  const panel = byId("controls");
  addToggle(panel, "stand-in wireframe", true, (v) => { standin.mode = v ? "wire" : "off"; requestRender(); });
  addToggle(panel, "show levels", false, (v) => { ground.surface.shading = v ? "levels" : "lit"; requestRender(); });
  addNumber(panel, "error px", errorPx, (v) => { errorPx = v; requestRender(); });

  const setDisplay = (d: Display) => {
    if (d.shading) ground.surface.shading = d.shading;
    if (d.standin) standin.mode = d.standin;
    if (d.actors !== undefined) actors.group.visible = d.actors;
    if (d.contacts !== undefined) contacts.group.visible = d.contacts;
    if (d.background) scene.background = new THREE.Color(...d.background);
    if (d.surfaceColor) ground.surface.color = new THREE.Color(...d.surfaceColor);
    if (d.panels !== undefined) {
      for (const id of ["stats", "contact", "controls", "timeline"]) byId(id).style.display = d.panels ? "" : "none";
    }
    return renderNow();
  };

  const api = {
    ready: false,
    stats,
    scene: json,
    get gaps() { return gaps; },
    setCamera(eye: number[], target: number[]) {
      camera.position.set(eye[0], eye[1], eye[2]);
      controls.target.set(target[0], target[1], target[2]);
      controls.update();
      return renderNow();
    },
    /** Show the frame nearest time code `f`. */
    setFrame(f: number) {
      let best = 0;
      json.frames.forEach((t, i) => { if (Math.abs(t - f) < Math.abs(json.frames[best] - f)) best = i; });
      setFrameIndex(best);
      return renderNow();
    },
    setErrorPx(px: number) { errorPx = px; return renderNow(); },
    setUniformLevel(n: number) { ground.uniformLevel = n; return renderNow(); },
    setStitching(on: boolean) { ground.stitch = on; return renderNow(); },
    setDisplay,
    renderNow,
    levelHistogram: () => ground.levelHistogram(),
    /** Mean milliseconds and frames per second over `frames` synchronous frames. */
    benchmark(frames: number) {
      const start = performance.now();
      for (let i = 0; i < frames; i++) renderNow();
      const ms = (performance.now() - start) / frames;
      return { msPerFrame: ms, fps: 1000 / ms };
    },
    /** Per-frame CPU work over `runs` updates: culling and levels, and with the draws' regrouping. */
    cpuBenchmark(runs: number) {
      const height = renderer.getDrawingBufferSize(new THREE.Vector2()).y;
      const levels: number[] = [], all: number[] = [];
      for (let i = 0; i < runs; i++) {
        const g = ground.view(camera, height, errorPx);
        levels.push(g.levelsMs);
        all.push(g.cpuMs);
      }
      const mean = (a: number[]) => a.reduce((x, y) => x + y, 0) / a.length;
      const median = (a: number[]) => [...a].sort((x, y) => x - y)[a.length >> 1];
      return { levelsMeanMs: mean(levels), levelsMedianMs: median(levels), meanMs: mean(all), medianMs: median(all) };
    },
    /** Transform-feedback readback of the shader's surface at grid vertices (test mode). */
    evaluateGrid(q: GridQuery) {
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
}

main().catch((err) => {
  document.body.textContent = `palooza view failed: ${err}`;
  (window as unknown as { paloozaError: string }).paloozaError = String(err);
});
