"""Viewer benchmark: adaptive tessellation plus culling against uniform subdivision for a
layout camera and a shot camera over a terrain (10k faces, and 500k with
--faces-per-side 708) at a 1-pixel error target, in headless Chromium (WebGL2 on
SwiftShader): triangles drawn, per-frame CPU work with the hierarchy's top-down culling
into ranges (levels in the vertex shader) and with culling and levelling every patch on
the CPU, frames per second (CPU and GPU: the levels' and the per-patch culling's cost
on the GPU shows there).

Run: .venv/bin/python benchmarks/bench_viewer.py [--runs 3] [--faces-per-side 708]
"""

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parents[1] / "tests"))
from viewer_support import browser, grid_mesh, viewer_page, write_shot  # noqa: E402

FACES_PER_SIDE = 100  # 10,000 faces
FACE = 2.0  # metres a side
VIEWPORT = (1280, 720)
# Uniform subdivision is drawn for its frame rate only up to this many triangles.
UNIFORM_DRAW_LIMIT = 20_000_000


def layout_camera(half):
    """Eye 4 m above the ground 15 m in from a corner, looking 35 m ahead across the
    whole terrain (of half-width ``half``)."""
    return [-half + 15.0, 4.0, -half + 15.0], [-half + 40.0, 0.5, -half + 40.0]


def shot_camera(half):
    """Eye 12 m above the ground 30 m in from a corner, looking down at 60 degrees: about
    a 30 m stretch of ground in view, whatever the terrain's size."""
    eye = np.array([-half + 30.0, 12.0, -half + 30.0])
    ahead = 12.0 / np.tan(np.radians(60.0)) / np.sqrt(2.0)
    return eye.tolist(), (eye + [ahead, -12.0, ahead]).tolist()


def hills(x, z):
    """Terrain heights: long rolling hills with shorter bumps on them (metres)."""
    return 4.0 * np.sin(0.05 * x) * np.cos(0.04 * z) + 0.8 * np.sin(0.21 * x + 0.13 * z)


def measure(page, cpu_runs=300, frames=10):
    """Stats, CPU ms (mean and best over ``cpu_runs``) and FPS of the current view."""
    stats = page.evaluate("palooza.renderNow()")
    cpu = page.evaluate(f"palooza.cpuBenchmark({cpu_runs})")
    fps = page.evaluate(f"palooza.benchmark({frames})")
    return stats, cpu, fps


def measure_view(page, camera):
    """Both cullings, the adaptive draw and the uniform comparison from ``camera``: the
    per-patch culling draws each patch on its own level, so its stats give the triangles
    the adaptive levels draw and the level uniform subdivision needs."""
    page.evaluate("palooza.setUniformLevel(0)")
    page.evaluate(f"palooza.setCamera({camera[0]}, {camera[1]})")
    page.evaluate("palooza.setCulling('flat')")
    per_patch = page.evaluate("palooza.renderNow()")
    flat = page.evaluate("palooza.cpuBenchmark(50)")
    page.evaluate("palooza.setCulling('hierarchy')")
    # Fewer repetitions where one takes a large part of a second.
    adaptive, cpu, fps = measure(page, cpu_runs=300 if flat["meanMs"] < 20 else 100,
                                 frames=10 if quick(per_patch) else 3)
    level = per_patch["uniformLevel"]
    uniform = uniform_fps = None
    if 2 * level**2 * adaptive["patchesTotal"] <= UNIFORM_DRAW_LIMIT:
        page.evaluate(f"palooza.setUniformLevel({level})")
        uniform, _, uniform_fps = measure(page, cpu_runs=1, frames=1)
        page.evaluate("palooza.setUniformLevel(0)")
    return {"adaptive": adaptive, "per_patch": per_patch, "cpu": cpu, "flat": flat, "fps": fps,
            "uniform": uniform, "uniform_fps": uniform_fps, "level": level}


def quick(stats):
    """Whether a frame is quick enough to draw ten of."""
    return stats["frameMs"] < 2000


def run_once(shot, cameras):
    with browser() as chromium, viewer_page(chromium, shot, size=VIEWPORT) as (page, _):
        page.evaluate(
            "d => palooza.setDisplay(d)", {"standin": "off", "contacts": False, "panels": False}
        )
        page.evaluate("palooza.setErrorPx(1)")
        return {name: measure_view(page, camera) for name, camera in cameras.items()}


def report(name, n, runs):
    best = min(runs, key=lambda r: r["cpu"]["levelsMeanMs"])
    a, f, u = best["adaptive"], best["per_patch"], best["uniform"]
    uniform_triangles = u["triangles"] if u else 2 * best["level"] ** 2 * a["patchesTotal"]
    total = a["patchesTotal"]
    print(
        f"Viewer: {name} over a {n**2:,}-face terrain, 1 px error target, "
        f"{VIEWPORT[0]}x{VIEWPORT[1]}, Chromium + SwiftShader (best of {len(runs)} runs)"
    )
    print(f"{'':38}{'adaptive + culling':>22}{'uniform':>16}")
    print(
        f"{'patches drawn / total':38}{a['patchesDrawn']:>14,} / {total:<6,}"
        f"{total:>9,} / {total:<6,}"
    )
    print(
        f"{'patches culled (frustum, back)':38}{a['culledFrustum']:>15,}, {a['culledBack']:<6,}"
        f"{'-':>15}"
    )
    print(
        f"{'  culling each patch: drawn':38}{f['patchesDrawn']:>22,}"
        f" ({f['culledFrustum']:,} frustum-, {f['culledBack']:,} back-culled)"
    )
    print(f"{'grid level':38}{'1-64 per patch':>22}{best['level']:>16}")
    print(
        f"{'triangles drawn (each patch its level)':38}{f['triangles']:>22,}"
        f"{uniform_triangles:>16,}" + ("" if u else " (counted, not drawn)")
    )
    print(f"{'triangles, adaptive / uniform':38}{f['triangles'] / uniform_triangles:>22.1%}"
          f"{'(target <= 20%)':>16}")
    print(f"{'triangles in the draws (collapsed too)':38}{a['triangles']:>22,}"
          f"   ({a['triangles'] / uniform_triangles:.1%} of uniform)")
    cpu, flat = best["cpu"], best["flat"]
    print(
        f"{'CPU per frame: culling + levels':38}{cpu['levelsMeanMs']:>19.2f} ms mean, "
        f"{cpu['levelsMedianMs']:.2f} ms median (target <= 2 ms)"
    )
    print(
        f"{'  + handing the ranges to the draws':38}{cpu['meanMs']:>19.2f} ms mean, "
        f"{cpu['medianMs']:.2f} ms median"
    )
    print(
        f"{'  culling and levelling each patch':38}{flat['levelsMeanMs']:>19.2f} ms mean, "
        f"{flat['meanMs']:.2f} ms with the draws"
    )
    print(f"{'hierarchy nodes opened, ranges drawn':38}{a['nodesVisited']:>14,}, {a['ranges']:<6,}")
    uniform_fps = f"{best['uniform_fps']['fps']:>16.3f}" if u else f"{'not drawn':>16}"
    print(f"{'frames per second (SwiftShader)':38}{best['fps']['fps']:>22.2f}{uniform_fps}")
    print(f"{'  ms per frame (CPU + GPU)':38}{best['fps']['msPerFrame']:>22.0f}"
          + (f"{best['uniform_fps']['msPerFrame']:>16.0f}" if u else ""))
    print(
        "all runs: culling + levels mean ms "
        + ", ".join(f"{r['cpu']['levelsMeanMs']:.2f}" for r in runs)
        + "; adaptive FPS "
        + ", ".join(f"{r['fps']['fps']:.2f}" for r in runs)
    )
    print()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3, help="repetitions; the best is reported")
    parser.add_argument("--faces-per-side", type=int, default=FACES_PER_SIDE,
                        help="terrain of N x N faces, 2 m each (708: 500k faces)")
    args = parser.parse_args()
    n = args.faces_per_side
    half = n * FACE / 2
    cameras = {"layout camera": layout_camera(half),
               "shot camera looking down": shot_camera(half)}
    with tempfile.TemporaryDirectory() as tmp:
        points, counts, indices = grid_mesh(n, size=n * FACE, height=hills)
        shot = write_shot(Path(tmp) / "terrain.usda", points, counts, indices)
        runs = [run_once(shot, cameras) for _ in range(args.runs)]
    for name in cameras:
        report(name, n, [r[name] for r in runs])


if __name__ == "__main__":
    main()
