"""The rest-pose modes on undented frames: how much of the rest's detail comes back (issue 11).

On each case of the posed family (``dent_family.family(posed=True)``) the region is
pulled from a frame with no dent in it, in two poses of the rest:
- ``affine``: the rest under a random affine map (a rotation, a scale of 0.7 to 1.4 per
  axis, a shear and a shift), which the rest mode's fitted map takes exactly;
- ``smooth``: the case's own bend, twist or squash, whose part beyond the fitted map
  the rest mode interpolates across the region.
For ``fair`` with ``rest=`` and Delta Mush (at 5 and 20 iterations: on an undented
frame its fewest iterations are its best) it prints the RMS distance of the region to
the frame it was given, over the RMS of the dent the case has: the error an undented
region picks up. ``--markdown`` prints the table as Markdown.
"""

import argparse

import numpy as np
from dent_family import family

from palooza.dent import pull

METHODS = {"fair, rest=": ("fair", None), "deltamush, 5": ("deltamush", 5),
           "deltamush, 20": ("deltamush", 20)}


def affine(rng, points):
    """``points`` under a random affine map: rotation, per-axis scale, shear, shift."""
    turn = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    shear = np.eye(3) + np.triu(rng.uniform(-0.3, 0.3, (3, 3)), 1)
    matrix = turn @ np.diag(rng.uniform(0.7, 1.4, 3)) @ shear
    return points @ matrix.T + rng.uniform(-1.0, 1.0, 3)


def errors(case, rng):
    """{(pose, method): the region's RMS error over the dent's RMS} for one case."""
    weights = case.weights if case.weights is not None else case.region
    region = case.region

    def rms(X, Y):
        return float(np.sqrt(np.mean(np.sum((X - Y)[region] ** 2, axis=1))))

    dent = rms(case.dented, case.truth)
    out = {}
    for pose, frame in (("affine", affine(rng, case.rest)), ("smooth", case.truth)):
        for name, (method, iterations) in METHODS.items():
            X = pull(frame, case.faces, weights, method, iterations, case.rest)
            out[pose, name] = rms(X, frame) / dent
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=100)
    parser.add_argument("--seed", type=int, default=11)
    parser.add_argument("--markdown", action="store_true")
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed + 1000)
    rows = [errors(case, rng) for case in family(args.count, args.seed, posed=True)]
    header = ["pose", "method", "cases", "median", "90th percentile", "worst",
              "at rounding (below 1e-9)"]
    cells = []
    for pose in ("affine", "smooth"):
        for name in METHODS:
            e = np.array([r[pose, name] for r in rows])
            cells.append([pose, name, str(len(e)), f"{np.median(e):.1e}",
                          f"{np.quantile(e, 0.9):.1e}", f"{e.max():.1e}",
                          f"{100 * np.mean(e < 1e-9):.0f}%"])
    if args.markdown:
        print("| " + " | ".join(header) + " |")
        print("|" + "---|" * len(header))
        for c in cells:
            print("| " + " | ".join(c) + " |")
    else:
        for c in [header] + cells:
            print("  ".join(f"{x:>16s}" for x in c))


if __name__ == "__main__":
    main()
