"""A prim's animated world pose on every frame: read from a stage, authored over it.

Shared by the jobs that animate a prim's transform (roll, rig, orient, cycle, retime,
contact). The animator's custom ops (``xformOp:*:custom``) are left out when reading
and kept on top when authoring. A ball is a track with a radius. A frame range
(:class:`~palooza.usd.frames.FrameRange`) chooses the frames solved and written.
"""

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from pxr import Sdf, Usd, UsdGeom

from palooza.errors import PaloozaError
from palooza.usd import layer, stage
from palooza.usd.frames import FrameRange


@dataclass
class Track:
    """A prim's sampled world pose: times, origins, rotations (w, x, y, z), parent
    matrices (USD row-vector convention), the local scale to keep (None if unit), the
    names of its custom ops and the mask of frames to author (None: all of them)."""

    frames: np.ndarray
    positions: np.ndarray
    rotations: np.ndarray
    parents: np.ndarray
    scale: np.ndarray | None
    custom: list[str]
    written: np.ndarray | None = None

    @property
    def written_frames(self) -> np.ndarray:
        """The frames :func:`author_track` writes."""
        return self.frames if self.written is None else self.frames[self.written]


def read_track(shot_stage: Usd.Stage, prim_path: str, frames: ArrayLike | None = None,
               span: "FrameRange | str | None" = None, history: bool = True) -> Track:
    """Sample the prim at ``prim_path`` on ``frames`` (default: every frame it is animated).

    span: a :class:`FrameRange` (or its text) to write; the track is then sampled on
    :meth:`FrameRange.solve` of its animated frames and ``written`` marks the range.
    """
    prim = stage.require_prim(shot_stage, prim_path)
    written = None
    frame_span = FrameRange.of(span)
    if frames is None:
        frames = stage.frame_range(prim)
        if frame_span is not None:
            frames, written = frame_span.solve(frames, prim_path, history)
    frames = np.asarray(frames, dtype=float)
    matrices = stage.procedural_matrices(prim, frames)
    parents = stage.parent_matrices(prim, frames)
    scale = np.linalg.norm((matrices[0] @ np.linalg.inv(parents[0]))[:3, :3], axis=1)
    return Track(frames, stage.world_positions(prim, frames, matrices),
                 stage.world_rotations(matrices), parents,
                 None if np.allclose(scale, 1.0) else scale, stage.custom_ops(prim), written)


def read_ball(shot_stage: Usd.Stage, ball_path: str, radius: float | None = None,
              span: "FrameRange | str | None" = None,
              history: bool = True) -> tuple[Track, np.ndarray]:
    """The ball's :class:`Track` on every frame of its animation (or as ``span`` and
    ``history`` say, see :func:`read_track`) and its (N,) radius: ``radius`` if given,
    else the ``UsdGeom.Sphere``'s world radius."""
    track = read_track(shot_stage, ball_path, span=span, history=history)
    if radius is None:
        radii = stage.sphere_radii(shot_stage.GetPrimAtPath(ball_path), track.frames)
    else:
        radii = np.full(len(track.frames), float(radius))
    bad = ~(np.isfinite(radii) & (radii > 0.0))
    if bad.any():
        i = int(np.argmax(bad))
        raise PaloozaError(f"ball radius must be positive and finite (got {radii[i]:g} "
                           f"at time {track.frames[i]:g})")
    return track, radii


def author_track(shot_stage: Usd.Stage, prim_path: str | Sdf.Path, track: Track,
                 positions: ArrayLike, orientations: ArrayLike | None) -> None:
    """Author ``prim_path``'s new world pose on the track's frames into the stage's edit
    target, keeping its parents, local scale and custom ops from ``track``;
    orientations (N, 4), or None to author translation only. Only the track's
    ``written`` frames are authored."""
    prim = shot_stage.OverridePrim(prim_path)
    if not prim.IsA(UsdGeom.Xformable):
        raise PaloozaError(f"{prim_path} is not Xformable")
    layer.author_world_pose(prim, track.frames, positions, orientations, track.parents,
                            track.scale, keep=track.custom, write=track.written)
