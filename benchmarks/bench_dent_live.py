"""Live speed of dent pulling: a Puller set up once, then called per frame (issue 11).

A 2,000-vertex region on a 51,200-vertex ellipsoid (``dent_cases.belly`` at scale 2.5)
animated over ``--frames`` frames (the dent deepening, the body swaying): the set-up
time and the per-frame time of each set-up-once method, the rest-free default, the
rest-pose mode and Delta Mush (the deformer artists scrub with), and for comparison one
frame of the frame-by-frame methods. Per-frame times are the median and the worst over
the frames. Then the same for the default on a bent tube, where it picks the torus
base (``dent_cases.neck`` across the bend at scale 3.5: its 5,500-vertex region on a
56,000-vertex mesh), whose per-frame fit is nonlinear. ``--markdown`` prints the tables
as Markdown.
"""

import argparse
import time

import numpy as np
from dent_cases import belly, neck

from palooza.dent import Puller


def frames(case, count):
    """Frames of the case: the dent deepening and the whole body swaying."""
    dent = case.dented - case.truth
    for t in np.linspace(0.0, 1.0, count):
        sway = 0.05 * t * np.c_[np.sin(case.truth[:, 2]), np.zeros(len(dent)),
                                np.zeros(len(dent))]
        yield case.truth + sway + (0.5 + t) * dent


def measure(case, region, method, count, rest=None, iterations=None):
    start = time.perf_counter()
    puller = Puller(case.dented, case.F, region, method=method, iterations=iterations,
                    rest=rest)
    setup = time.perf_counter() - start
    times = []
    for P in frames(case, count):
        start = time.perf_counter()
        puller(P)
        times.append(time.perf_counter() - start)
    return setup, float(np.median(times)), float(np.max(times))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=50)
    parser.add_argument("--markdown", action="store_true")
    args = parser.parse_args()
    case = belly(scale=2.5)
    centre = case.truth[np.argmax(case.dented[:, 0])]
    region = np.argsort(np.linalg.norm(case.truth - centre, axis=1))[:2000]
    rows = [
        ("fair (default)", *measure(case, region, "fair", args.frames)),
        ("fair, rest=", *measure(case, region, "fair", args.frames, rest=case.truth)),
    ]
    for k in (10, 20, 50):
        rows.append((f"deltamush, {k} iterations",
                     *measure(case, region, "deltamush", args.frames, case.truth, k)))
    for method in ("biharmonic", "taubin"):
        rows.append((f"{method} (per frame)", *measure(case, region, method, 3)))
    table(f"{len(region)}-vertex region on a {len(case.truth)}-vertex ellipsoid, "
          f"{args.frames} frames", rows, args.markdown)
    _, setup, median, _ = rows[0]
    print(f"\nA 200-frame shot with the default: {setup + 200 * median:.2f} s of pulling "
          f"(set-up + 200 median frames), before USD reading and writing.\n")
    tube = neck("across", scale=3.5)
    region = np.flatnonzero(tube.region)
    rows = [("fair (default: the torus base)", *measure(tube, region, "fair", args.frames)),
            ("deltamush, 20 iterations",
             *measure(tube, region, "deltamush", args.frames, tube.truth, 20))]
    table(f"{len(region)}-vertex region on a {len(tube.truth)}-vertex bent tube, "
          f"{args.frames} frames", rows, args.markdown)


def table(title, rows, markdown):
    """Print the rows (method, set-up s, median and worst per-frame s) under the title."""
    header = ["method", "set-up s", "per frame ms (median)", "per frame ms (worst)"]
    print(title)
    if markdown:
        print("| " + " | ".join(header) + " |\n|" + "---|" * len(header))
    for name, setup, median, worst in rows:
        cells = [name, f"{setup:.3f}", f"{1e3 * median:.2f}", f"{1e3 * worst:.2f}"]
        print(("| " + " | ".join(cells) + " |") if markdown
              else "  ".join(f"{c:>30}" for c in cells))


if __name__ == "__main__":
    main()
