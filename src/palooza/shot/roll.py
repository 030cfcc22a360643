"""Roll a shot's ball: ``palooza roll`` as a job on an open stage or on files."""

import os
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from pxr import Usd

from palooza import rolling
from palooza.usd import layer, stage
from palooza.usd.frames import FrameRange
from palooza.usd.ground import Ground, ball_contact
from palooza.usd.track import Track, author_track, read_ball


def roll_stage(shot_stage: Usd.Stage, ball_path: str, radius: float | None = None,
               disabled: Callable[[np.ndarray], np.ndarray] | None = None,
               contact: ArrayLike | None = None, normals: ArrayLike | None = None,
               ground: str | None = None,
               tolerance: float | None = None,
               frames: "FrameRange | str | None" = None) -> tuple[Track, np.ndarray]:
    """Roll the ball at ``ball_path`` and author its transform into the stage's edit target.

    radius: stage units, or None to read a ``UsdGeom.Sphere``'s radius. disabled: a
    function from the frame array to a bool mask of frames whose step is switched off.
    contact, normals: optional per-frame ground contact flags and normals (the ground
    tools provide them); normals default to the stage's up axis. ground: path of a
    UsdGeom.Mesh whose limit surface gives both instead (see
    :func:`palooza.usd.ground.ball_contact`; ``tolerance`` is its air-time gap).
    frames: a :class:`~palooza.usd.frames.FrameRange` (or ``"A-B[xSTEP]"``) to write;
    rolling integrates from the first sample, so the ball is solved on every frame (and
    the range's sub-frames) and only the range is authored. contact and normals then
    follow the solved frames (``track.frames``). Returns the track and the (N, 4)
    orientations on ``track.frames``; ``track.written`` marks the range.
    """
    info = stage.stage_info(shot_stage)
    track, radii = read_ball(shot_stage, ball_path, radius, span=frames)
    if ground is not None:
        normals, contact, _ = ball_contact(Ground(shot_stage, ground), track.frames,
                                           track.positions, radii, tolerance)
    enabled = None if disabled is None else ~disabled(track.frames)
    q = rolling.roll(track.positions, radii, normals=info.up if normals is None else normals,
                     enabled=enabled, start=track.rotations[0], contact=contact)
    author_track(shot_stage, ball_path, track, track.positions, q)
    return track, q


def roll_shot(input_path: str | os.PathLike, ball_path: str, output_path: str | os.PathLike,
              **options: Any) -> tuple[Track, np.ndarray]:
    """:func:`roll_stage` on the shot at ``input_path``, written as a layer over it."""
    return layer.write_over(input_path, output_path, roll_stage, ball_path, **options)
