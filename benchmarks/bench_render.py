"""Contact-sheet benchmark: ``palooza render`` of the demo shot (12 frames of 400 x 300,
the ground's limit surface, the marked ball, the character and its gaps) in software.

Run: .venv/bin/python benchmarks/bench_render.py [--runs 3]
"""

import argparse
import tempfile
from pathlib import Path

import numpy as np
from timing import best

from palooza.apps.demo import scene
from palooza.apps.demo.run import run as run_demo
from palooza.apps.render import render_sheet
from palooza.shot.render import render_stage
from palooza.usd.stage import open_stage

FRAMES = np.unique(np.round(np.linspace(scene.FIRST, scene.LAST, 12)))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3, help="repetitions; the best is reported")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        shot = run_demo(Path(tmp) / "demo")["walking"]
        stage = open_stage(shot)
        pictures = render_stage(stage, FRAMES, scene.GROUND, scene.BALL, scene.CHARACTER)
        draw = best(lambda: render_stage(stage, FRAMES, scene.GROUND, scene.BALL,
                                         scene.CHARACTER), args.runs)
        whole = best(lambda: render_sheet(shot, Path(tmp) / "sheet.png", scene.GROUND,
                                          scene.BALL, scene.CHARACTER), args.runs)
    h, w = pictures.images.shape[1:3]
    print(f"palooza render: the demo shot, {len(FRAMES)} frames of {w} x {h}, through "
          f"{pictures.camera} (best of {args.runs} runs)")
    print(f"{'':44}{'seconds':>10}")
    print(f"{'drawing (render_stage)':44}{draw:>10.2f}")
    print(f"{'  per frame':44}{draw / len(FRAMES):>10.3f}")
    print(f"{'sheet (open the shot, draw, lay out, write)':44}{whole:>10.2f}"
          "   (target: a few seconds)")


if __name__ == "__main__":
    main()
