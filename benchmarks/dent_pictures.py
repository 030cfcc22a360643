"""Pictures of dent pulling for the README (docs/images/dent_*.png), from the benchmark cases.

Each method is shown at its best iteration count, found as in ``bench_dent.py``: a
profile across the planar trough, and maps of the distance to the undented surface on
the curved cases. Run: ``.venv/bin/python benchmarks/dent_pictures.py``.
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from bench_dent import LADDERS, best_run  # noqa: E402
from dent_cases import belly, elbow, neck, plane_trough  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

OUT = Path(__file__).resolve().parent.parent / "docs" / "images"
SHOWN = ["laplacian", "taubin", "geodesic", "biharmonic", "fair"]


def trough_profile():
    case = plane_trough()
    # The vertices nearest the line across the trough's middle, sorted across it.
    across = np.flatnonzero(np.abs(case.truth[:, 0]) < 0.013)
    across = across[np.argsort(case.truth[across, 1])]
    fig, ax = plt.subplots(figsize=(7.5, 3.2), dpi=90)
    ax.plot(case.truth[across, 1], case.dented[across, 2], "k--", lw=1.5, label="dented input")
    for method in SHOWN:
        count, rms, *_, X = best_run(case, method, LADDERS[method])
        ax.plot(case.truth[across, 1], X[across, 2], lw=1.4,
                label=f"{method} ({count} it., RMS {rms:.2f})")
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel("across the trough")
    ax.set_ylabel("height")
    ax.set_title("Plane trough: profile across the middle, each method at its best")
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(OUT / "dent_trough_profile.png")
    plt.close(fig)


def error_maps():
    cases = [neck("across"), neck("along"), belly(), elbow()]
    fig = plt.figure(figsize=(12, 9.6), dpi=62)
    columns = ["input"] + SHOWN
    for row, case in enumerate(cases):
        e0 = case.distance(case.dented)
        scale = e0[case.region].max()
        # Show the surface within 0.6 of the deepest point of the dent.
        centre = case.truth[np.argmax(np.where(case.region, e0, 0.0))]
        near = np.linalg.norm(case.truth - centre, axis=1) < 0.6
        faces = case.F[near[case.F].all(axis=1)]
        for col, method in enumerate(columns):
            if method == "input":
                X, label = case.dented, "input"
            else:
                count, rms, *_, X = best_run(case, method, LADDERS[method])
                label = f"{method}\n{count} it., RMS {rms:.2f}"
            ax = fig.add_subplot(len(cases), len(columns), row * len(columns) + col + 1,
                                 projection="3d")
            _draw(ax, X, faces, case.distance(X) / scale)
            ax.set_title(label if row or method != "input" else f"{case.name}\ninput", fontsize=8)
            if method == "input":
                ax.text2D(0.0, 0.02, case.name, transform=ax.transAxes, fontsize=8)
    fig.suptitle("Distance to the undented surface (relative to the initial max; "
                 "yellow = 1, purple = 0)", fontsize=10)
    fig.tight_layout()
    fig.savefig(OUT / "dent_error_maps.png")
    plt.close(fig)


def _draw(ax, X, faces, value):
    colours = plt.cm.viridis(np.clip(value[faces].mean(axis=1), 0.0, 1.0))
    ax.add_collection3d(Poly3DCollection(X[faces], facecolors=colours, edgecolor="none"))
    used = X[np.unique(faces)]
    lo, hi = used.min(axis=0), used.max(axis=0)
    centre, half = (lo + hi) / 2, (hi - lo).max() / 2
    for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre, strict=True):
        setter(c - half, c + half)
    # Look along the direction the shown surface extends least: the normal of a patch,
    # the bend's axis for a bent tube.
    view = np.linalg.svd(used - used.mean(axis=0), full_matrices=False)[2][-1]
    ax.view_init(elev=np.degrees(np.arcsin(np.clip(view[2], -1.0, 1.0))),
                 azim=np.degrees(np.arctan2(view[1], view[0])))
    ax.set_axis_off()


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    trough_profile()
    error_maps()
    for png in sorted(OUT.glob("dent_*.png")):
        print(f"{png} ({png.stat().st_size // 1024} KB)")


if __name__ == "__main__":
    main()
