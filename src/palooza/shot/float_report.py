"""How far a ground's polygonal stand-in sits above its limit surface: ``palooza float-report``.

Characters placed on the stand-in float by these heights in the render (the talk,
section 3); the report gives the numbers and a height map of where.
"""

from dataclasses import dataclass

import numpy as np

from palooza.errors import PaloozaError
from palooza.io import progress
from palooza.io.atomic import atomic_path, refuse_inputs
from palooza.usd import layer, stage
from palooza.usd.frames import FrameRange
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
    frame = float(shot_stage.GetStartTimeCode() if frame is None else frame)
    return float_series_stage(shot_stage, ground_path, [frame], density)[0]


def float_series_stage(shot_stage, ground_path, frames, density=3):
    """:func:`float_report_stage` on each time code of ``frames`` (a sequence, or a
    :class:`~palooza.usd.frames.FrameRange` or its text ``"A-B[xSTEP]"``): a list of
    :class:`FloatReport`, one per frame (None: the stage's start). The ground is read
    once; a deforming or moving ground gets its limit surface rebuilt per frame."""
    if int(density) < 1:
        raise PaloozaError(f"density must be at least 1 (got {density})")
    if isinstance(frames, (str, FrameRange)):
        frames = FrameRange.of(frames).times()
    frames = [float(shot_stage.GetStartTimeCode() if f is None else f) for f in frames]
    bad = [f for f in frames if not np.isfinite(f)]
    if bad:
        raise PaloozaError(f"frame must be finite (got {bad[0]})")
    ground = Ground(shot_stage, ground_path)
    up = stage.stage_info(shot_stage).up
    reports = []
    for frame in progress.bar(frames, f"measuring {ground_path}", min_items=10):
        points, heights, face, weight = ground.stand_in_heights(frame, int(density))
        reports.append(FloatReport(ground_path, frame, points, heights, face, weight, up))
    return reports


def float_report(input_path, ground_path, png=None, frame=None, **options):
    """:func:`float_report_stage` on the shot at ``input_path``; with ``png``, its height
    map written there too (see :func:`float_series`)."""
    return float_series(input_path, ground_path, [frame], png, **options)[0]


def float_series(input_path, ground_path, frames, png=None, **options):
    """:func:`float_series_stage` on the shot at ``input_path``; with ``png``, the height
    map of the frame where the stand-in floats highest written there (refused before any
    work if that would overwrite an input)."""
    inputs = layer.input_files(input_path)
    if png is not None:
        refuse_inputs(png, inputs)
    reports = float_series_stage(stage.open_stage(input_path), ground_path, frames, **options)
    if png is not None:
        write_height_map(highest(reports), png, inputs)
    return reports


def highest(reports):
    """The report, of several frames', where the stand-in floats highest."""
    return max(reports, key=lambda r: r.heights[r.highest])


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
