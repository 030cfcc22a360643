"""How far a ground's polygonal stand-in sits above its limit surface: ``palooza float-report``.

Characters placed on the stand-in float by these heights in the render (the talk,
section 3); the report gives the numbers and a height map of where.
"""

from dataclasses import dataclass

import numpy as np

from palooza.errors import PaloozaError
from palooza.io.atomic import atomic_path, refuse_inputs
from palooza.usd import layer, stage
from palooza.usd.ground import Ground


@dataclass
class FloatReport:
    """Stand-in samples and their signed heights above the limit surface at one frame.

    points (n, 3) world samples on the polygons; heights (n,) positive where the
    stand-in is above the limit surface; face (n,) USD face index; weight (n,) the
    area each sample stands for; up (3,) the stage's up axis.
    """

    ground: str
    frame: float
    points: np.ndarray
    heights: np.ndarray
    face: np.ndarray
    weight: np.ndarray
    up: np.ndarray

    @property
    def highest(self):
        return int(np.argmax(self.heights))

    @property
    def lowest(self):
        return int(np.argmin(self.heights))

    @property
    def mean(self):
        """Area-weighted mean height over the stand-in."""
        return float(np.average(self.heights, weights=self.weight)) if self.weight.sum() > 0 \
            else float(self.heights.mean())


def float_report_stage(shot_stage, ground_path, frame=None, density=3):
    """Measure the stand-in of ``ground_path`` against its limit surface at ``frame``
    on an open stage (nothing is authored).

    frame: a time code (default: the stage's start time code); density: samples per
    triangle side (see :meth:`Ground.stand_in_heights`).
    """
    if int(density) < 1:
        raise PaloozaError(f"density must be at least 1 (got {density})")
    ground = Ground(shot_stage, ground_path)
    frame = float(shot_stage.GetStartTimeCode() if frame is None else frame)
    if not np.isfinite(frame):
        raise PaloozaError(f"frame must be finite (got {frame})")
    points, heights, face, weight = ground.stand_in_heights(frame, int(density))
    return FloatReport(ground_path, frame, points, heights, face, weight,
                       stage.stage_info(shot_stage).up)


def float_report(input_path, ground_path, png=None, **options):
    """:func:`float_report_stage` on the shot at ``input_path``; with ``png``, its height
    map written there too (refused before any work if that would overwrite an input)."""
    inputs = layer.input_files(input_path)
    if png is not None:
        refuse_inputs(png, inputs)
    report = float_report_stage(stage.open_stage(input_path), ground_path, **options)
    if png is not None:
        write_height_map(report, png, inputs)
    return report


def write_height_map(report, path, inputs=()):
    """A PNG, seen from above, of the stand-in's height over the limit surface, at
    ``path``, which may be none of ``inputs``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    axes = [i for i in range(3) if report.up[i] == 0.0]
    flat = report.points[:, axes]
    if int(np.argmax(report.up)) == 1:
        flat = flat * [1.0, -1.0]  # Y up, seen from above: x to the right, -z upward
    limit = max(float(np.abs(report.heights).max()), 1e-12)
    fig, ax = plt.subplots(figsize=(7, 6), dpi=110)
    # Samples shared by neighbouring triangles appear once in the triangulation.
    _, first = np.unique(np.round(flat, 9), axis=0, return_index=True)
    art = ax.tripcolor(flat[first, 0], flat[first, 1], report.heights[first],
                       shading="gouraud", cmap="RdBu_r", vmin=-limit, vmax=limit)
    top = report.highest
    ax.plot(*flat[top], marker="x", color="k", markersize=10)
    ax.set_aspect("equal")
    ax.set_title(f"{report.ground}: stand-in height above the limit surface "
                 f"(frame {report.frame:g})", fontsize=9)
    fig.colorbar(art, ax=ax, label="height (stage units)")
    with atomic_path(path, inputs) as tmp:
        fig.savefig(tmp, format="png")
    plt.close(fig)
