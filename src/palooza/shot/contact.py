"""Ground contact on the limit surface: ``palooza contact`` as a job.

A ball placed on the polygonal stand-in floats above the rendered (limit) ground, or
sinks into it where the ground is concave (the talk, section 3). This job moves the
ball and the named contact points (feet) onto the limit surface and reports the gap.
"""

import os
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from pxr import Usd

from palooza.errors import PaloozaError
from palooza.usd import layer, stage
from palooza.usd.frames import FrameRange
from palooza.usd.ground import Ground, check_tolerance, rest_ball, signed_distance
from palooza.usd.track import author_track, read_ball, read_track


@dataclass
class Correction:
    """What contact did to one prim: per frame its gap to the limit surface before
    (positive: floating above it) and whether it was moved onto the surface."""

    path: str
    frames: np.ndarray
    gap: np.ndarray
    moved: np.ndarray

    @property
    def largest_float(self) -> tuple[float, float]:
        """(gap, frame) of the largest float corrected (0, nan when none)."""
        return _extreme(self, np.argmax, lambda g: g > 0)

    @property
    def largest_sink(self) -> tuple[float, float]:
        """(gap, frame) of the deepest penetration corrected (0, nan when none)."""
        return _extreme(self, np.argmin, lambda g: g < 0)


def _extreme(c, pick, sign):
    mask = c.moved & sign(c.gap)
    if not mask.any():
        return 0.0, float("nan")
    i = np.flatnonzero(mask)[pick(c.gap[mask])]
    return float(c.gap[i]), float(c.frames[i])


def contact_stage(shot_stage: Usd.Stage, ground_path: str, ball_path: str | None = None,
                  feet: Sequence[str] = (), radius: float | None = None,
                  tolerance: float | None = None,
                  frames: "FrameRange | str | None" = None) -> list[Correction]:
    """Put the ball and the feet of a shot on the ground's limit surface, authored into
    the stage's edit target.

    ground_path: a UsdGeomMesh (Catmull-Clark unless its subdivisionScheme says
    otherwise), animated or not. ball_path: the ball (a UsdGeom.Sphere, or any
    Xformable with ``radius``), placed so it touches the surface. feet: paths of
    contact points (Xformables) moved onto the surface. tolerance: frames where a
    prim's gap exceeds it are air time and keep their animation; default:
    :meth:`Ground.air_tolerance`, so anything resting on the polygons is corrected.
    Rotations, scale and custom ops are kept. frames: a
    :class:`~palooza.usd.frames.FrameRange` (or ``"A-B[xSTEP]"``): each frame is placed
    on its own, so only the range is solved and written (the default tolerance is
    still measured on the first animated frame). Returns the list of
    :class:`Correction`.
    """
    if ball_path is None and not feet:
        raise PaloozaError("nothing to place: give a ball and/or feet")
    ground = Ground(shot_stage, ground_path)
    ball, radii = (read_ball(shot_stage, ball_path, radius, span=frames, history=False)
                   if ball_path is not None else (None, None))
    tracks = [read_track(shot_stage, path, _frames(shot_stage, path, ball, frames))
              for path in feet]
    first = _natural(shot_stage, ball_path if ball is not None else feet[0])[0]
    tolerance = check_tolerance(tolerance)
    if tolerance is None:
        tolerance = ground.air_tolerance(first)
    corrections, poses = [], []
    if ball_path is not None and ball is not None and radii is not None:
        placed, gap, moved = rest_ball(ground, ball.frames, ball.positions, radii, tolerance)
        corrections.append(Correction(ball_path, ball.frames, gap, moved))
        poses.append((ball_path, ball, placed))
    for path, track in zip(feet, tracks, strict=True):
        hit = ground.closest_point(track.frames, track.positions)
        gap = signed_distance(hit, track.positions)
        moved = gap <= tolerance
        corrections.append(Correction(path, track.frames, gap, moved))
        poses.append((path, track, np.where(moved[:, None], hit.point, track.positions)))
    for path, track, placed in poses:
        author_track(shot_stage, path, track, placed, track.rotations)
    return corrections


def contact_shot(input_path: str | os.PathLike, ground_path: str, output_path: str | os.PathLike,
                 **options: Any) -> list[Correction]:
    """:func:`contact_stage` on the shot at ``input_path``, written as a layer over it."""
    return layer.write_over(input_path, output_path, contact_stage, ground_path, **options)


def _natural(shot, path):
    """Every frame of the prim's animation."""
    return stage.frame_range(stage.require_prim(shot, path))


def _frames(shot, path, ball, span):
    """A foot's frames: the ball's when there is one, else its own animation's (or the
    part of it that ``span`` names)."""
    if ball is not None:
        return ball.frames
    natural = _natural(shot, path)
    return natural if span is None else FrameRange.of(span).within(natural, path)
