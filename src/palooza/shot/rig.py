"""Rig a shot's character into its ball: ``palooza rig`` as a job.

Reads the ball's animated world pose (as rolled by ``palooza roll`` or keyed by hand),
makes the character follow its centre and solves the hand/foot guides on the inner
shell, then authors all of it into the stage's edit target.
"""

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pxr import Sdf, Usd

from palooza import rig
from palooza.geometry import quaternion as quat
from palooza.geometry import sphere
from palooza.usd import layer, stage
from palooza.usd.frames import FrameRange
from palooza.usd.track import author_track, read_ball, read_track

DEFAULT_THICKNESS_METERS = 0.02


@dataclass
class GuideSpec:
    """A hand or foot: the prim it drives, optional (azimuth, elevation) placement in
    character space at the first frame (else the prim's position is projected onto the
    shell), and a function from frames to the bool mask of frames where it rolls."""

    prim: str
    angles: tuple[float, float] | None = None
    rolls: Callable[[NDArray[np.float64]], ArrayLike] | None = field(default=None, repr=False)


def rig_stage(shot_stage: Usd.Stage, ball_path: str, character_path: str,
              guides: Sequence[GuideSpec] = (), offset: ArrayLike | None = None,
              thickness: float | None = None, radius: float | None = None,
              forward: ArrayLike = (0.0, 0.0, 1.0),
              frames: "FrameRange | str | None" = None) -> dict[str, rig.GuideTrack]:
    """Make the character ride the ball and keep its guides on the inner shell.

    offset: character root minus ball centre, (3,) stage units; default the offset at
    the first frame. thickness: shell thickness in stage units; default 2 cm (through
    the stage's metersPerUnit). frames: a :class:`~palooza.usd.frames.FrameRange` to
    write; guides are integrated from the first frame, so every frame is solved and
    only the range authored. Returns {guide prim path: GuideTrack} over the solved
    frames.
    """
    info = stage.stage_info(shot_stage)
    ball, radii = read_ball(shot_stage, ball_path, radius, span=frames)
    times = ball.frames
    ball_prim = shot_stage.GetPrimAtPath(ball_path)
    orient = stage.world_rotations(stage.world_matrices(ball_prim, times))
    char = read_track(shot_stage, character_path, times)
    char.written = ball.written
    if offset is None:
        offset = char.positions[0] - ball.positions[0]
    root = rig.follow(ball.positions, offset)
    char_orient = char.rotations
    if thickness is None:
        thickness = DEFAULT_THICKNESS_METERS / info.meters_per_unit
    shell = rig.inner_radius(radii, thickness)
    tracks = {}
    for spec in guides:
        prim = stage.require_prim(shot_stage, spec.prim)
        rolls = np.zeros(len(times), np.bool_) if spec.rolls is None else spec.rolls(times)
        if spec.angles is None:
            start = stage.world_positions(prim, times[:1])[0] - ball.positions[0]
        else:
            local = sphere.direction(*spec.angles, up=info.up, forward=forward)
            start = quat.rotate(char_orient[0], local)
        tracks[spec.prim] = rig.guide(start, ball.positions, orient, shell, rolls,
                                      character=char_orient, up=info.up, forward=forward)
    author_track(shot_stage, character_path, char, root, char_orient)
    rows = np.ones(len(times), np.bool_) if ball.written is None else ball.written
    for path, track in tracks.items():
        _author_guide(shot_stage, path, times, track, rows)
    return tracks


def rig_shot(input_path: str | os.PathLike, ball_path: str, character_path: str,
             output_path: str | os.PathLike, guides: Sequence[GuideSpec] = (),
             **options: Any) -> dict[str, rig.GuideTrack]:
    """:func:`rig_stage` on the shot at ``input_path``, written as a layer over it."""
    return layer.write_over(input_path, output_path, rig_stage, ball_path, character_path,
                            guides, **options)


def _author_guide(out, path, frames, track, rows):
    """The guide prim becomes a locator at the guide's world position, with its
    parameters and mode as time-sampled ``palooza:guide:*`` attributes, on the
    ``rows`` of ``frames``."""
    prim = out.OverridePrim(path)
    frames = frames[rows]
    parents = stage.parent_matrices(prim, frames)
    layer.author_world_pose(prim, frames, track.positions[rows], None, parents)
    attrs = {
        "palooza:guide:azimuth": (Sdf.ValueTypeNames.Double, track.azimuth),
        "palooza:guide:elevation": (Sdf.ValueTypeNames.Double, track.elevation),
        "palooza:guide:rolls": (Sdf.ValueTypeNames.Bool, track.rolls),
    }
    for name, (type_name, values) in attrs.items():
        layer.set_samples(prim.CreateAttribute(name, type_name, custom=True), frames,
                          values[rows])
