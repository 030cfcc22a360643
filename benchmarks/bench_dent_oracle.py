"""How far a selection among the default's kinds of fill could go: the oracle's pick.

For every single-part case of the generated family (``dent_family.py``), each candidate
fill of the validated default (:data:`palooza.dent.fairing.CANDIDATES`) and two that it
leaves out (the triharmonic fill of the positions and the quartic-harmonic offset from
the cubic base) fill the region; its RMS distance to the undented surface is divided by
the whole-mesh biharmonic fill's (``biharmonic_reference``), errors floored as in
``bench_dent_family.py``. The oracle picks, per case, the candidate with the smallest
ratio (it reads the truth, which no selection can); its median bounds what any rule
choosing among these fills can reach on the family.
"""

import argparse
import warnings

import numpy as np
from bench_dent_family import FLOOR, measure
from dent_family import biharmonic_reference, family

from palooza.dent.fairing import BASES, CANDIDATES, region_parts
from palooza.dent.polyharmonic import PolyharmonicFill, fill_operators
from palooza.dent.pull import DentPatch
from palooza.errors import PaloozaError

EXTRA = ((None, 3), ("cubic", 4))


def candidate(V, F, free, base, order, operators):
    """The positions of the patch V, F with ``free`` filled by one candidate, or None."""
    if base is None:
        return PolyharmonicFill(V, F, free, order, operators)(V)
    fitted = BASES[base](V, F, free, 3)
    if not fitted.applies:
        return None
    B = fitted(V)
    X = V.copy()
    # Order 0: the base alone (it fills the region itself).
    X[free] = (B + PolyharmonicFill(V, F, free, order, operators)(V - B) if order else B)[free]
    return X


def case_ratios(case):
    """{candidate name: ratio to the reference} for a single-part case, else None."""
    weights = case.weights if case.weights is not None else case.region
    patch = DentPatch(case.dented, case.faces, weights)
    V, F, free = patch.V[patch.vertices], patch.faces, patch.free
    if len(region_parts(F, free)) != 1:
        return None
    rms0, _ = measure(case, case.dented)
    floor = FLOOR * rms0
    whole = np.zeros(len(patch.V), dtype=bool)
    whole[patch.vertices[free]] = True
    reference = biharmonic_reference(patch.V, patch.triangles, whole)[patch.vertices]
    ref_rms, _ = measure(case, patch.blend(patch.V, reference))
    operators = fill_operators(V, F)
    ratios = {}
    for base, order in CANDIDATES + EXTRA:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                X = candidate(V, F, free, base, order, operators)
        except PaloozaError:
            continue
        if X is not None and np.isfinite(X).all():
            rms, _ = measure(case, patch.blend(patch.V, X))
            ratios[f"{base or 'positions'} k={order}"] = (rms + floor) / (ref_rms + floor)
    return ratios


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=40)
    parser.add_argument("--seed", type=int, default=11)
    parser.add_argument("--max-vertices", type=int, default=60_000,
                        help="leave out larger cases (the 100,000-vertex ones)")
    args = parser.parse_args()
    default_set = {f"{b or 'positions'} k={k}" for b, k in CANDIDATES}
    rows = []
    for case in family(args.count, args.seed):
        if len(case.truth) > args.max_vertices:
            continue
        ratios = case_ratios(case)
        if ratios:
            rows.append(ratios)
            print(f"{case.name[:50]:50s} " + " ".join(f"{k} {v:.3f}" for k, v in ratios.items()),
                  flush=True)
    print(f"\n{len(rows)} single-part cases (seed {args.seed})")
    print("| picked from | median oracle ratio | share at or below 0.5 | share below 0.99 |")
    print("|---|---|---|---|")
    for label, names in (("the default's candidates", default_set), ("those and the two left out",
                                                                     None)):
        best = np.array([min(v for k, v in r.items() if names is None or k in names)
                         for r in rows])
        print(f"| {label} | {np.median(best):.3f} | {100 * np.mean(best <= 0.5):.0f}% | "
              f"{100 * np.mean(best < 0.99):.0f}% |")


if __name__ == "__main__":
    main()
