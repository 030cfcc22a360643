"""Viewer benchmark: adaptive tessellation plus culling against uniform subdivision for a
layout camera over a 10k-face terrain at a 1-pixel error target, in headless Chromium
(WebGL2 on SwiftShader): triangles drawn, per-frame CPU work, frames per second.

Run: .venv/bin/python benchmarks/bench_viewer.py [--runs 3]
"""

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parents[1] / "tests"))
from viewer_support import browser, grid_mesh, viewer_page, write_shot  # noqa: E402

FACES_PER_SIDE = 100  # 10,000 faces
SIZE = 200.0  # metres
VIEWPORT = (1280, 720)
# Eye 7 m above the ground near a corner, looking 35 m ahead across the whole terrain.
LAYOUT_CAMERA = ([-85.0, 4.0, -85.0], [-60.0, 0.5, -60.0])


def hills(x, z):
    """Terrain heights: long rolling hills with shorter bumps on them (metres)."""
    return 4.0 * np.sin(0.05 * x) * np.cos(0.04 * z) + 0.8 * np.sin(0.21 * x + 0.13 * z)


def measure(page, cpu_runs=300, frames=10):
    """Stats, CPU ms (mean and best over ``cpu_runs``) and FPS of the current view."""
    stats = page.evaluate("palooza.renderNow()")
    cpu = page.evaluate(f"palooza.cpuBenchmark({cpu_runs})")
    fps = page.evaluate(f"palooza.benchmark({frames})")
    return stats, cpu, fps


def run_once(shot):
    with browser() as chromium, viewer_page(chromium, shot, size=VIEWPORT) as (page, _):
        page.evaluate(
            "d => palooza.setDisplay(d)", {"standin": "off", "contacts": False, "panels": False}
        )
        page.evaluate(f"palooza.setCamera({LAYOUT_CAMERA[0]}, {LAYOUT_CAMERA[1]})")
        page.evaluate("palooza.setErrorPx(1)")
        adaptive, cpu, fps = measure(page)
        level = adaptive["uniformLevel"]
        page.evaluate(f"palooza.setUniformLevel({level})")
        uniform, _, uniform_fps = measure(page, cpu_runs=1, frames=1)
        return {
            "adaptive": adaptive,
            "cpu": cpu,
            "fps": fps,
            "uniform": uniform,
            "uniform_fps": uniform_fps,
            "level": level,
        }


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3, help="repetitions; the best is reported")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        points, counts, indices = grid_mesh(FACES_PER_SIDE, size=SIZE, height=hills)
        shot = write_shot(Path(tmp) / "terrain.usda", points, counts, indices)
        runs = [run_once(shot) for _ in range(args.runs)]
    best = min(runs, key=lambda r: r["cpu"]["levelsMeanMs"])
    a, u = best["adaptive"], best["uniform"]
    ratio = a["triangles"] / u["triangles"]
    print(
        f"Viewer: layout camera over a {FACES_PER_SIDE**2}-face terrain, 1 px error target, "
        f"{VIEWPORT[0]}x{VIEWPORT[1]}, Chromium + SwiftShader (best of {args.runs} runs)"
    )
    print(f"{'':34}{'adaptive + culling':>20}{'uniform':>16}")
    print(
        f"{'patches drawn / total':34}{a['patchesDrawn']:>12} / {a['patchesTotal']:<5}"
        f"{u['patchesDrawn']:>9} / {u['patchesTotal']:<5}"
    )
    print(
        f"{'patches culled (frustum, back)':34}{a['culledFrustum']:>13}, {a['culledBack']:<5}"
        f"{'-':>15}"
    )
    print(f"{'grid level':34}{'1-64 per patch':>20}{best['level']:>16}")
    print(f"{'triangles drawn':34}{a['triangles']:>20,}{u['triangles']:>16,}")
    print(f"{'triangles, adaptive / uniform':34}{ratio:>20.1%}{'(target <= 20%)':>16}")
    cpu = best["cpu"]
    print(
        f"{'CPU per frame: culling + levels':34}{cpu['levelsMeanMs']:>17.2f} ms mean, "
        f"{cpu['levelsMedianMs']:.2f} ms median (target <= 2 ms)"
    )
    print(
        f"{'  + regrouping the draws':34}{cpu['meanMs']:>17.2f} ms mean, "
        f"{cpu['medianMs']:.2f} ms median"
    )
    print(
        f"{'frames per second (SwiftShader)':34}{best['fps']['fps']:>20.2f}"
        f"{best['uniform_fps']['fps']:>16.3f}"
    )
    print(
        "all runs: culling + levels mean ms "
        + ", ".join(f"{r['cpu']['levelsMeanMs']:.2f}" for r in runs)
        + "; adaptive FPS "
        + ", ".join(f"{r['fps']['fps']:.2f}" for r in runs)
    )


if __name__ == "__main__":
    main()
