"""Orient a shot's character along its path: ``palooza orient`` as a job."""

import os
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from pxr import Usd

from palooza import orient
from palooza.usd import layer, stage
from palooza.usd.frames import FrameRange
from palooza.usd.track import Track, author_track, read_track


def orient_stage(shot_stage: Usd.Stage, prim_path: str, forward: ArrayLike = (0, 0, 1),
                 ball: str | None = None, min_speed: float | None = None,
                 smoothing: float = 0.0,
                 frames: "FrameRange | str | None" = None) -> tuple[Track, np.ndarray]:
    """Aim the character at ``prim_path`` along its motion; author it into the edit target.

    forward: the character's forward axis at rest; its up axis is the stage's up axis,
    which is also the ground normal. ball: prim path of a ball whose motion (the rolling
    data) drives the aim instead of the character's own; the character keeps its own
    positions. min_speed, smoothing: see :func:`palooza.orient.aim`. frames: a range to
    write (see :func:`palooza.shot.roll.roll_stage`: the aim holds its heading and
    smooths over neighbours, so every frame is solved and only the range authored).
    Returns the track of the character and the (N, 4) world orientations.
    """
    up = stage.stage_info(shot_stage).up
    driver = read_track(shot_stage, ball, span=frames) if ball else None
    if driver is None:
        track = read_track(shot_stage, prim_path, span=frames)
    else:
        track = read_track(shot_stage, prim_path, driver.frames)
        track.written = driver.written
    source = track if driver is None else driver
    q = orient.aim(source.positions, normals=up, forward=forward, up=up, min_speed=min_speed,
                   smoothing=smoothing)
    author_track(shot_stage, prim_path, track, track.positions, q)
    return track, q


def orient_shot(input_path: str | os.PathLike, prim_path: str, output_path: str | os.PathLike,
                **options: Any) -> tuple[Track, np.ndarray]:
    """:func:`orient_stage` on the shot at ``input_path``, written as a layer over it."""
    return layer.write_over(input_path, output_path, orient_stage, prim_path, **options)
