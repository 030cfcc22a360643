// The page's panels: stats, contact gaps, display toggles and the timeline.
import type { GroundStats } from "../ground/ground";

export function showStats(el: HTMLElement, s: GroundStats & { frameMs: number }): void {
  el.textContent = [
    `frame     ${s.frameMs.toFixed(1)} ms`,
    `patches   ${s.patchesTotal} total`,
    `          ${s.visible} drawn`,
    `          ${s.outsideFrustum + s.backFacing} culled (${s.outsideFrustum} frustum, ${s.backFacing} back)`,
    `triangles ${s.triangles.toLocaleString("en-US")}`,
    `levels    ${s.cpuMs.toFixed(2)} ms cpu`,
  ].join("\n");
}

export function showContacts(el: HTMLElement, gaps: { name: string; gap: number }[], color: (g: number) => string): void {
  el.replaceChildren();
  if (!gaps.length) return;
  const worst = gaps.reduce((a, b) => (Math.abs(b.gap) > Math.abs(a.gap) ? b : a));
  const head = document.createElement("div");
  head.className = "gap";
  head.style.color = color(worst.gap);
  head.textContent = `largest gap ${worst.gap.toFixed(4)} (${worst.name})`;
  el.append(head);
  for (const g of gaps) {
    const row = document.createElement("div");
    row.style.color = color(g.gap);
    row.textContent = `${g.name.padEnd(12)} ${g.gap.toFixed(4)}`;
    el.append(row);
  }
}

/** A labelled control appended to `parent`; `onChange` gets the new value. */
export function addToggle(parent: HTMLElement, label: string, checked: boolean, onChange: (v: boolean) => void): void {
  const box = document.createElement("input");
  box.type = "checkbox";
  box.checked = checked;
  box.addEventListener("change", () => onChange(box.checked));
  const l = document.createElement("label");
  l.append(box, ` ${label}`);
  parent.append(l);
}

export function addNumber(parent: HTMLElement, label: string, value: number, onChange: (v: number) => void): void {
  const input = document.createElement("input");
  input.type = "number";
  input.min = "0.1";
  input.step = "0.5";
  input.value = String(value);
  input.style.width = "4em";
  input.addEventListener("change", () => {
    const v = Number(input.value);
    if (v > 0) onChange(v);
  });
  const l = document.createElement("label");
  l.append(`${label} `, input);
  parent.append(l);
}

export interface Timeline {
  set(frameIndex: number): void;
  /** Start or stop playing; returns whether it now plays. */
  toggle(): boolean;
}

/** A drop-down of `options` appended to `parent`; `onChange` gets the chosen index. */
export function addChoice(parent: HTMLElement, label: string, options: string[], onChange: (i: number) => void): HTMLSelectElement {
  const select = document.createElement("select");
  options.forEach((text, i) => select.append(new Option(text, String(i))));
  select.addEventListener("change", () => onChange(Number(select.value)));
  const l = document.createElement("label");
  l.append(`${label} `, select);
  parent.append(l);
  return select;
}

/** Scrub slider and play button over `frames` (time codes), replacing what `el` held. */
export function timeline(el: HTMLElement, frames: number[], fps: number, onFrame: (i: number) => void): Timeline {
  const play = document.createElement("button");
  play.textContent = "play";
  const slider = document.createElement("input");
  slider.type = "range";
  slider.min = "0";
  slider.max = String(frames.length - 1);
  slider.value = "0";
  const label = document.createElement("span");
  const set = (i: number) => {
    slider.value = String(i);
    label.textContent = `frame ${frames[i]}`;
  };
  slider.addEventListener("input", () => onFrame(Number(slider.value)));
  let timer = 0;
  const toggle = () => {
    if (timer) {
      clearInterval(timer);
      timer = 0;
      play.textContent = "play";
      return false;
    }
    play.textContent = "pause";
    timer = window.setInterval(() => onFrame((Number(slider.value) + 1) % frames.length), 1000 / fps);
    return true;
  };
  play.addEventListener("click", toggle);
  el.replaceChildren(play, slider, label);
  set(0);
  return { set, toggle };
}
