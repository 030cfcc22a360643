"""Dent pulling against ground truth: every method at its best iteration count, and speed.

Accuracy: on each case of ``dent_cases.py``, the RMS and max distance of the
region to the undented surface after pulling, relative to the dent's own, and how wide
the dent is after (area deviating by more than 10% of the initial depth, relative to
before). Speed: a 2,000-vertex region on a ~50,000-vertex mesh. ``--quick`` for a
smaller run, ``--speed`` for the speed table alone, ``--markdown`` to print the tables as
Markdown (for the README).
"""

import argparse
import time

import numpy as np
from dent_cases import all_cases, belly

from palooza.dent import DEFAULT, METHODS, pull
from palooza.dent.geodesic import dent_directions, trace_length

# Every method that works without a rest pose (deltamush needs one: bench_dent_family.py
# --posed measures it).
REST_FREE = [m for m in METHODS if m != "deltamush"]
LADDERS = {
    "fair": [1, 2, 3, 5],
    "geodesic": [5, 10, 20, 40, 80, 160],
    "biharmonic": [1, 2, 3, 5],
    "laplacian": [1, 2, 5, 10, 20, 50, 100, 200, 500, 1000],
    "taubin": [1, 2, 5, 10, 20, 50, 100, 200, 500, 1000],
    "flow": [1, 2, 3, 5, 10, 20, 50],
}


def measure(case, X):
    """RMS, max and width of the remaining dent relative to the initial one."""
    e0, e = case.distance(case.dented), case.distance(X)
    r = case.region
    area = case.areas()
    threshold = 0.1 * e0[r].max()
    width = area[e > threshold].sum() / area[e0 > threshold].sum()
    return (np.sqrt(np.mean(e[r] ** 2)) / np.sqrt(np.mean(e0[r] ** 2)),
            e[r].max() / e0[r].max(), width)


def best_run(case, method, ladder):
    """Step the method up its iteration ladder and keep the count with the lowest RMS.

    Returns (iterations, RMS, max, width, seconds spent up to it, positions).

    Every method's iteration is a function of the current surface alone, so stepping
    from the previous rung gives the same result as a fresh run of that many.
    """
    X, done, best, spent = case.dented, 0, None, 0.0
    for count in ladder:
        start = time.perf_counter()
        X = pull(X, case.F, case.region, method=method, iterations=count - done)
        spent += time.perf_counter() - start
        done = count
        rms, mx, width = measure(case, X)
        if best is None or rms < best[1]:
            best = (count, rms, mx, width, spent, X)
    return best


def accuracy(scale):
    rows = []
    for case in all_cases(scale):
        e0 = case.distance(case.dented)[case.region]
        head = (case.name, int(case.region.sum()), np.sqrt(np.mean(e0 ** 2)), e0.max(),
                orientation(case))
        results = {m: best_run(case, m, LADDERS[m]) for m in REST_FREE}
        rows.append((head, results))
    return rows


def orientation(case):
    """Share of the dent's core (over 30% of its depth) where the talk's maximal-curvature
    geodesic, traced on the dented input, runs across the dent (within 45 degrees)."""
    idx = np.flatnonzero(case.region)
    depth = case.distance(case.dented)[idx]
    core = depth > 0.3 * depth.max()
    d, _ = dent_directions(case.dented, case.F, idx[core],
                           trace_length(case.dented, case.F, case.region))
    return float(np.mean(np.abs(np.sum(d * case.across[idx[core]], axis=1)) > np.sqrt(0.5)))


def speed(repeats):
    case = belly(scale=2.5)
    centre = case.truth[np.argmax(case.dented[:, 0])]
    region = np.argsort(np.linalg.norm(case.truth - centre, axis=1))[:2000]
    times = {}
    for method in REST_FREE:
        runs = []
        for _ in range(1 if method == "geodesic" else repeats):
            start = time.perf_counter()
            pull(case.dented, case.F, region, method=method)
            runs.append(time.perf_counter() - start)
        times[method] = (min(runs), max(runs), len(runs))
    return len(case.truth), len(region), times


def print_tables(rows, size, times, markdown):
    sep = " | " if markdown else "  "
    lines = []
    header = ["case", "method", "iterations", "RMS after", "max after", "width after"]
    if markdown:
        lines += ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    else:
        lines.append(sep.join(f"{h:>12}" for h in header))
    for (name, count, rms0, max0, across), results in rows:
        title = (f"{name} ({count} region vertices, dent RMS {rms0:.4f}, max {max0:.4f}; "
                 f"geodesic orientation across the dent at {100 * across:.0f}% of its core)")
        lines.append(f"| **{title}** |||||| " if markdown else title)
        order = sorted(results, key=lambda m: results[m][1])
        for m in order:
            it, rms, mx, width = results[m][:4]
            label = f"{m} (default)" if m == DEFAULT else m
            cells = ["", label, str(it), f"{rms:.4f}", f"{mx:.4f}", f"{width:.2f}"]
            lines.append(("| " + " | ".join(cells) + " |") if markdown
                         else sep.join(f"{c:>12}" for c in cells))
    n, k, _ = size
    lines.append("")
    lines.append(f"Speed: {k}-vertex region on a {n}-vertex mesh, default iterations "
                 "(validation, patch extraction and the method; best and worst of the runs)")
    if markdown:
        lines += ["", "| method | best s | worst s | runs |", "|---|---|---|---|"]
    for m, (best, worst, runs) in sorted(times.items(), key=lambda x: x[1]):
        lines.append(f"| {m} | {best:.3f} | {worst:.3f} | {runs} |" if markdown
                     else f"{m:>12}  {best:8.3f} s  (worst {worst:.3f} s, {runs} runs)")
    print("\n".join(lines))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="half-resolution cases")
    parser.add_argument("--markdown", action="store_true")
    parser.add_argument("--repeats", type=int, default=3, help="speed runs per method")
    parser.add_argument("--speed", action="store_true", help="only the speed table")
    args = parser.parse_args()
    rows = [] if args.speed else accuracy(0.5 if args.quick else 1.0)
    n, k, times = speed(args.repeats)
    print_tables(rows, (n, k, None), times, args.markdown)


if __name__ == "__main__":
    main()
