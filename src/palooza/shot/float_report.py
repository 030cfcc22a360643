"""How far a ground's polygonal stand-in sits above its limit surface: ``palooza float-report``.

Characters placed on the stand-in float by these heights in the render (the talk,
section 3); the report gives the numbers and a height map of where.
"""

import os
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from pxr import Usd

from palooza.errors import PaloozaError
from palooza.io import progress
from palooza.io.atomic import atomic_path, refuse_inputs
from palooza.usd import layer, stage
from palooza.usd.frames import FrameRange
from palooza.usd.ground import Ground

if TYPE_CHECKING:
    import matplotlib.figure


@dataclass
class FloatReport:
    """Stand-in samples and their signed heights above the limit surface at one frame.

    points (n, 3) world samples on the polygons; heights (n,) positive where the
    stand-in is above the limit surface; face (n,) USD face index; weight (n,) the
    area each sample stands for; up (3,) the stage's up axis; meters_per_unit: the
    stage's unit.
    """

    ground: str
    frame: float
    points: np.ndarray
    heights: np.ndarray
    face: np.ndarray
    weight: np.ndarray
    up: np.ndarray
    meters_per_unit: float = 1.0

    @property
    def highest(self) -> int:
        return int(np.argmax(self.heights))

    @property
    def lowest(self) -> int:
        return int(np.argmin(self.heights))

    @property
    def mean(self) -> float:
        """Area-weighted mean height over the stand-in."""
        return float(np.average(self.heights, weights=self.weight)) if self.weight.sum() > 0 \
            else float(self.heights.mean())


def float_report_stage(shot_stage: Usd.Stage, ground_path: str, frame: float | None = None,
                       density: int = 3) -> FloatReport:
    """Measure the stand-in of ``ground_path`` against its limit surface at ``frame``
    on an open stage (nothing is authored).

    frame: a time code (default: the stage's start time code); density: samples per
    triangle side (see :meth:`Ground.stand_in_heights`).
    """
    frame = float(shot_stage.GetStartTimeCode() if frame is None else frame)
    return float_series_stage(shot_stage, ground_path, [frame], density)[0]


def float_series_stage(shot_stage: Usd.Stage, ground_path: str,
                       frames: "Sequence[float | None] | FrameRange | str",
                       density: int = 3) -> list[FloatReport]:
    """:func:`float_report_stage` on each time code of ``frames`` (a sequence, or a
    :class:`~palooza.usd.frames.FrameRange` or its text ``"A-B[xSTEP]"``): a list of
    :class:`FloatReport`, one per frame (None: the stage's start). The ground is read
    once; a deforming or moving ground gets its limit surface rebuilt per frame."""
    if int(density) < 1:
        raise PaloozaError(f"density must be at least 1 (got {density})")
    named = FrameRange.of(frames).times() if isinstance(frames, str | FrameRange) else frames
    times = [float(shot_stage.GetStartTimeCode() if f is None else f) for f in named]
    bad = [f for f in times if not np.isfinite(f)]
    if bad:
        raise PaloozaError(f"frame must be finite (got {bad[0]})")
    ground = Ground(shot_stage, ground_path)
    info = stage.stage_info(shot_stage)
    reports = []
    for frame in progress.bar(times, f"measuring {ground_path}", min_items=10):
        points, heights, face, weight = ground.stand_in_heights(frame, int(density))
        reports.append(FloatReport(ground_path, frame, points, heights, face, weight,
                                   info.up, info.meters_per_unit))
    return reports


def float_report(input_path: str | os.PathLike, ground_path: str,
                 png: str | os.PathLike | None = None, frame: float | None = None,
                 **options: Any) -> FloatReport:
    """:func:`float_report_stage` on the shot at ``input_path``; with ``png``, its height
    map written there too (see :func:`float_series`)."""
    return float_series(input_path, ground_path, [frame], png, **options)[0]


def float_series(input_path: str | os.PathLike, ground_path: str,
                 frames: "Sequence[float | None] | FrameRange | str",
                 png: str | os.PathLike | None = None, **options: Any) -> list[FloatReport]:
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


def highest(reports: Sequence[FloatReport]) -> FloatReport:
    """The report, of several frames', where the stand-in floats highest."""
    return max(reports, key=lambda r: r.heights[r.highest])


UNIT_NAMES = {1.0: "m", 0.1: "dm", 0.01: "cm", 0.001: "mm"}


def unit_name(meters_per_unit: float) -> str:
    """How axis labels name the stage's unit: m, cm, ... or "units of 0.3048 m"."""
    for mpu, name in UNIT_NAMES.items():
        if np.isclose(meters_per_unit, mpu, rtol=1e-9):
            return name
    return f"units of {meters_per_unit:g} m"


def height_map_figure(report: FloatReport) -> "matplotlib.figure.Figure":
    """A matplotlib figure of the stand-in's height over the limit surface, seen from
    above (from +up) with the scene's own axes and coordinates: for Y up, x to the right
    and +z downward (as a camera looking down -Y sees them); for Z up, x to the right
    and +y upward. The highest point is marked and labelled; the colour bar is in the
    stage's unit."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    axes = [i for i in range(3) if report.up[i] == 0.0]
    flat = report.points[:, axes]
    unit = unit_name(report.meters_per_unit)
    limit = max(float(np.abs(report.heights).max()), 1e-12)
    fig, ax = plt.subplots(figsize=(7, 6), dpi=110)
    # Samples shared by neighbouring triangles appear once in the triangulation.
    _, first = np.unique(np.round(flat, 9), axis=0, return_index=True)
    art = ax.tripcolor(flat[first, 0], flat[first, 1], report.heights[first],
                       shading="gouraud", cmap="RdBu_r", vmin=-limit, vmax=limit)
    top = report.highest
    ax.plot(*flat[top], marker="x", color="k", markersize=10)
    names = "xyz"
    where = ", ".join(f"{names[k]} = {report.points[top, k]:.4g}" for k in axes)
    ax.annotate(f"max {report.heights[top]:.3g} {unit} at {where}", flat[top],
                xytext=(8, 8), textcoords="offset points", fontsize=8)
    ax.set_xlabel(f"{names[axes[0]]} ({unit})")
    ax.set_ylabel(f"{names[axes[1]]} ({unit})")
    if int(np.argmax(report.up)) == 1:
        ax.invert_yaxis()  # Y up, seen from above: +z points down the page
    ax.set_aspect("equal")
    ax.set_title(f"{report.ground}: stand-in height above the limit surface "
                 f"(frame {report.frame:g}, seen from +{names[int(np.argmax(report.up))]})",
                 fontsize=9)
    fig.colorbar(art, ax=ax, label=f"height above the limit surface ({unit})")
    return fig


def write_height_map(report: FloatReport, path: str | os.PathLike,
                     inputs: Sequence[str | os.PathLike] = ()) -> None:
    """Write :func:`height_map_figure` to a PNG at ``path``, which may be none of
    ``inputs``."""
    import matplotlib.pyplot as plt

    fig = height_map_figure(report)
    with atomic_path(path, inputs) as tmp:
        fig.savefig(tmp, format="png")
    plt.close(fig)
