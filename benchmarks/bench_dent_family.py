"""Dent pulling on the generated family (``dent_family.py``) against the biharmonic fill.

For every case and method: the RMS distance of the region to the undented surface,
its ratio to the whole-mesh biharmonic fill's (``biharmonic_reference``, libigl's
``igl.harmonic(V, F, fixed, V[fixed], 2)``), whether the dent got wider (area off the
truth by more than 10% of the dent's depth, after over before) and failures. Baselines
with an iteration count run at their best count on the case (Delta Mush also at the
better of its border pinned or not where the region reaches the mesh's open border; an
oracle: it reads the truth). ``--posed`` runs the rest-pose family: ``fair`` with
``rest=`` against Delta Mush.
Prints per-method summary tables (``--markdown`` for docs/benchmarks.md) and with
``--csv`` writes one row per case and method; ``--plot`` draws the ratio distribution.
"""

import argparse
import csv
import time
import warnings

import numpy as np
from dent_family import biharmonic_reference, family, held_out, knight_cases, legacy_cases

from palooza.dent import METHODS, Puller
from palooza.dent.pull import DentPatch
from palooza.errors import PaloozaError

LADDERS = {
    "fair": [1],
    "geodesic": [10, 30],
    "biharmonic": [1],
    "laplacian": [5, 20, 100, 500],
    "taubin": [5, 20, 100, 500],
    "flow": [1, 3],
    "deltamush": [5, 10, 20, 50, 100, 200, 500, 1000, 2000],
}
# Ratios are taken on errors floored at this share of the dent's own RMS, so two fills
# that both restore a plane exactly tie at 1 instead of dividing rounding noise.
FLOOR = 1e-3


def measure(case, X):
    """RMS over the region, and width after over before."""
    if not hasattr(case, "dent_distance"):
        case.dent_distance, case.vertex_areas = case.distance(case.dented), case.areas()
    e0, e, area = case.dent_distance, case.distance(X), case.vertex_areas
    threshold = 0.1 * e0[case.region].max()
    width = area[e > threshold].sum() / max(area[e0 > threshold].sum(), 1e-300)
    return float(np.sqrt(np.mean(e[case.region] ** 2))), float(width)


def run_method(case, patch, method, ladder, rest):
    """Best (rms, width, iterations, seconds) of the method over its ladder.

    The default and Delta Mush run as a :class:`Puller` on the whole mesh (its set-up
    included in the seconds; Delta Mush's once for each count); the others, stepping
    from the previous count, run on the patch as ``pull`` would.
    """
    weights = case.weights if case.weights is not None else case.region
    # Delta Mush at its best also picks whether the region's vertices on the mesh's open
    # border are pinned (moved, they pull a dent there; pinned, they do not shrink).
    pins = (False, True) if method == "deltamush" and patch.edge.any() else (False,)
    X, done, best, spent = patch.V[patch.vertices], 0, None, 0.0
    for count in ladder:
        start = time.perf_counter()
        if method == "fair":
            fulls = [Puller(case.dented, case.faces, weights, rest=rest)(case.dented)]
        elif method == "deltamush":
            fulls = [Puller(case.dented, case.faces, weights, method, count, rest,
                            pin_border=pin)(case.dented) for pin in pins]
        else:
            X = METHODS[method](X, patch.faces, patch.free, iterations=count - done)
            fulls = [patch.blend(patch.V, X)]
        spent += time.perf_counter() - start
        done = count
        for full in fulls:
            rms, width = measure(case, full)
            if best is None or rms < best[0]:
                best = (rms, width, count, spent)
    return best


def evaluate(cases, methods, geodesic_every=40, csv_path=None):
    """Rows per case: the dent's RMS, the reference's, and each method's results; with
    ``csv_path`` each case's rows are appended there as soon as it is done."""
    rows = []
    if csv_path:
        write_csv([], csv_path)
    for i, case in enumerate(cases):
        weights = case.weights if case.weights is not None else case.region
        rms0, _ = measure(case, case.dented)
        floor = FLOOR * rms0
        results = {}
        try:
            patch = DentPatch(case.dented, case.faces, weights)
        except PaloozaError as error:
            print(f"{case.name}: {error}")
            continue
        free = np.zeros(len(patch.V), dtype=bool)
        free[patch.vertices[patch.free]] = True
        ref = patch.blend(patch.V, biharmonic_reference(patch.V, patch.triangles,
                                                        free)[patch.vertices])
        ref_rms, ref_width = measure(case, ref)
        for method in methods:
            if method == "geodesic" and i % geodesic_every:
                continue
            if method == "deltamush" and case.rest is None:
                continue
            rest = case.rest if method in ("fair", "deltamush") else None
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("error", RuntimeWarning)
                    rms, width, it, seconds = run_method(case, patch, method, LADDERS[method],
                                                         rest)
                if not np.isfinite(rms):
                    raise ValueError("non-finite result")
                results[method] = dict(rms=rms, width=width, iterations=it, seconds=seconds,
                                       ratio=(rms + floor) / (ref_rms + floor), error="")
            except Exception as error:  # noqa: BLE001 (every failure is counted)
                results[method] = dict(rms=np.nan, width=np.nan, iterations=0, seconds=0,
                                       ratio=np.nan, error=f"{type(error).__name__}: {error}")
        rows.append(dict(case=case, rms0=rms0, ref_rms=ref_rms, ref_width=ref_width,
                         results=results))
        if csv_path:
            write_csv(rows[-1:], csv_path, append=True)
        print(f"{case.name:60s} n={len(case.truth):6d} region={int(case.region.sum()):5d} "
              f"ref {ref_rms / rms0:.3f} " + " ".join(
                  f"{m} {r['ratio']:.2f}" + ("!" if r["error"] else "")
                  for m, r in results.items()), flush=True)
    return rows


def summary(rows, methods):
    table = []
    for method in methods:
        got = [r["results"][method] for r in rows if method in r["results"]]
        if not got:
            continue
        ratios = np.array([g["ratio"] for g in got])
        ok = np.isfinite(ratios)
        widths = np.array([g["width"] for g in got])
        table.append(dict(
            method=method, cases=len(got), beats=float(np.mean(ratios[ok] < 0.99)),
            median=float(np.median(ratios[ok])), worst=float(np.max(ratios[ok])),
            above=int(np.sum(ratios[ok] > 1.0 + 1e-9)),
            widens=float(np.mean(widths[ok] > 1.0 + 1e-6)), failures=int(np.sum(~ok)),
            relative=float(np.median([g["rms"] / r["rms0"] for g, r in zip(
                got, [r for r in rows if method in r["results"]], strict=True)
                if np.isfinite(g["rms"])]))))
    return table


def print_summary(table, rows, markdown):
    header = ["method", "cases", "beats biharmonic", "median ratio", "worst ratio",
              "cases above 1", "widens", "failures", "median RMS / dent RMS"]
    cells = [[t["method"], str(t["cases"]), f"{100 * t['beats']:.0f}%", f"{t['median']:.3f}",
              f"{t['worst']:.3f}", str(t["above"]), f"{100 * t['widens']:.0f}%",
              str(t["failures"]), f"{t['relative']:.3f}"] for t in table]
    ref = np.median([r["ref_rms"] / r["rms0"] for r in rows])
    cells.append(["biharmonic reference", str(len(rows)), "", "1", "1", "",
                  f"{100 * np.mean([r['ref_width'] > 1 + 1e-6 for r in rows]):.0f}%", "",
                  f"{ref:.3f}"])
    if markdown:
        print("| " + " | ".join(header) + " |")
        print("|" + "---|" * len(header))
        for c in cells:
            print("| " + " | ".join(c) + " |")
    else:
        print("  ".join(f"{h:>14}" for h in header))
        for c in cells:
            print("  ".join(f"{x:>14}" for x in c))


def write_csv(rows, path, append=False):
    """One row per case and method; a new file starts with the header."""
    with open(path, "a" if append else "w", newline="") as f:
        out = csv.writer(f)
        if not append:
            out.writerow(["case", "surface", "tessellation", "dent", "vertices", "region",
                          "dent_rms", "reference_rms", "reference_width", "method", "rms",
                          "ratio", "width", "iterations", "seconds", "error"])
        for r in rows:
            c = r["case"]
            for m, g in r["results"].items():
                out.writerow([c.name, c.surface, c.tessellation, c.dent, len(c.truth),
                              int(c.region.sum()), r["rms0"], r["ref_rms"], r["ref_width"], m,
                              g["rms"], g["ratio"], g["width"], g["iterations"], g["seconds"],
                              g["error"]])


def read_csv(paths):
    """Rows as :func:`evaluate` returns them, from ``--csv`` files (no cases, names only)."""
    rows = {}
    for index, path in enumerate(paths):
        with open(path, newline="") as f:
            records = list(csv.DictReader(f))
        for r in records:
            case = argparse.Namespace(name=r["case"], surface=r["surface"], dent=r["dent"],
                                      tessellation=r["tessellation"])
            # Case names repeat across seeds, so files are told apart.
            row = rows.setdefault((index, r["case"]), dict(
                case=case, rms0=float(r["dent_rms"]), ref_rms=float(r["reference_rms"]),
                ref_width=float(r.get("reference_width", "nan")), results={}))
            row["results"][r["method"]] = dict(
                rms=float(r["rms"]), ratio=float(r["ratio"]), width=float(r["width"]),
                iterations=int(r["iterations"]), seconds=float(r["seconds"]), error=r["error"])
    return list(rows.values())


def print_breakdown(rows, method, against, markdown):
    """Per surface and per dent kind: cases, median and worst ratio of ``method``'s RMS to
    ``against``'s (the biharmonic reference, or another method), share below 1."""
    def ratio(r):
        g = r["results"].get(method)
        if g is None or not np.isfinite(g["rms"]):
            return np.nan
        floor = FLOOR * r["rms0"]
        base = r["ref_rms"] if against == "reference" else r["results"][against]["rms"]
        return (g["rms"] + floor) / (base + floor)
    for key in ("surface", "dent"):
        groups = {}
        for r in rows:
            groups.setdefault(getattr(r["case"], key), []).append(ratio(r))
        header = [key, "cases", f"median {method} / {against}", "worst", "share below 0.99",
                  "share at or below 0.5"]
        lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)] if markdown else []
        for name, values in sorted(groups.items()):
            v = np.array(values)
            v = v[np.isfinite(v)]
            cells = [name, str(len(v)), f"{np.median(v):.3f}", f"{v.max():.3f}",
                     f"{100 * np.mean(v < 0.99):.0f}%", f"{100 * np.mean(v <= 0.5):.0f}%"]
            lines.append("| " + " | ".join(cells) + " |" if markdown else "  ".join(cells))
        v = np.array([ratio(r) for r in rows])
        v = v[np.isfinite(v)]
        cells = ["all", str(len(v)), f"{np.median(v):.3f}", f"{v.max():.3f}",
                 f"{100 * np.mean(v < 0.99):.0f}%", f"{100 * np.mean(v <= 0.5):.0f}%"]
        lines.append("| " + " | ".join(cells) + " |" if markdown else "  ".join(cells))
        print("\n".join(lines) + "\n")


def plot(rows, methods, path, reference="biharmonic fill"):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4), dpi=100)
    for method in methods:
        ratios = np.sort([r["results"][method]["ratio"] for r in rows
                          if method in r["results"] and np.isfinite(
                              r["results"][method]["ratio"])])
        if len(ratios):
            ax.step(ratios, np.arange(1, len(ratios) + 1) / len(ratios), where="post",
                    label=f"{method} ({len(ratios)} cases)")
    ax.axvline(1.0, color="k", lw=0.8, ls="--")
    ax.axvline(0.5, color="k", lw=0.5, ls=":")
    ax.set_xscale("log")
    ax.set_xlabel(f"RMS error / RMS error of the {reference} (log)")
    ax.set_ylabel("share of cases at or below")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=200)
    parser.add_argument("--seed", type=int, default=11)
    parser.add_argument("--posed", action="store_true")
    parser.add_argument("--held-out", action="store_true",
                        help="the held-out surfaces (a wavy plane, a lumpy sphere)")
    parser.add_argument("--methods", default=",".join(METHODS))
    parser.add_argument("--only", type=int, nargs="*", help="case indices to run")
    parser.add_argument("--legacy", action="store_true", help="add the five hand-made cases")
    parser.add_argument("--knight", help="Knight_geom.usd of the OpenChessSet (usd-wg assets): "
                                         "add three dented knights")
    parser.add_argument("--markdown", action="store_true")
    parser.add_argument("--csv")
    parser.add_argument("--plot")
    parser.add_argument("--from-csv", nargs="+",
                        help="re-print the tables (and plot) of --csv runs")
    parser.add_argument("--against", default="reference",
                        help="breakdown of fair against this method (or the reference)")
    args = parser.parse_args()
    methods = args.methods.split(",")
    if args.from_csv:
        rows = read_csv(args.from_csv)
        methods = [m for m in methods if any(m in r["results"] for r in rows)]
        print_summary(summary(rows, methods), rows, args.markdown)
        print()
        print_breakdown(rows, "fair", args.against, args.markdown)
        if args.plot:
            plot(rows, methods, args.plot)
        return
    cases = held_out(args.count, args.seed) if args.held_out else \
        family(args.count, args.seed, posed=args.posed)
    if args.only:
        cases = [cases[i] for i in args.only]
    if args.legacy:
        cases += legacy_cases()
    if args.knight:
        cases += knight_cases(args.knight, posed=args.posed)
    rows = evaluate(cases, methods, csv_path=args.csv)
    print_summary(summary(rows, methods), rows, args.markdown)
    if args.plot:
        plot(rows, methods, args.plot)


if __name__ == "__main__":
    main()
