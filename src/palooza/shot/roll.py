"""Roll a shot's ball: ``palooza roll`` as a function."""

from dataclasses import dataclass

import numpy as np
from pxr import UsdGeom

from palooza import rolling
from palooza.errors import PaloozaError
from palooza.geometry import quaternion
from palooza.shot.ground import Ground, ball_contact
from palooza.usd import layer, stage


@dataclass
class BallTrack:
    """A ball's sampled motion: frames, world centres, radii and initial world orientation."""

    frames: np.ndarray
    positions: np.ndarray
    radius: np.ndarray
    start: np.ndarray
    parents: np.ndarray
    scale: np.ndarray | None
    custom: list[str]


def read_ball(shot_stage, ball_path, radius=None):
    """Sample the ball prim on every frame of its animation (any xformOp stack).

    Custom ops (``xformOp:*:custom``) are the animator's layer on top of the roll: the
    track is read without them, and they are kept when the roll is authored.
    """
    prim = stage.require_prim(shot_stage, ball_path)
    frames = stage.frame_range(prim)
    matrices = stage.procedural_matrices(prim, frames)
    positions = stage.world_positions(prim, frames, matrices)
    if radius is None:
        radii = stage.sphere_radii(prim, frames)
    else:
        radii = np.full(len(frames), float(radius))
    bad = ~(np.isfinite(radii) & (radii > 0.0))
    if bad.any():
        i = int(np.argmax(bad))
        raise PaloozaError(f"ball radius must be positive and finite (got {radii[i]:g} "
                           f"at time {frames[i]:g})")
    world = matrices[0]
    parents = stage.parent_matrices(prim, frames)
    local = world @ np.linalg.inv(parents[0])
    scale = np.linalg.norm(local[:3, :3], axis=1)
    rot = (world[:3, :3] / np.linalg.norm(world[:3, :3], axis=1)[:, None]).T
    return BallTrack(frames, positions, radii, quaternion.from_matrix(rot), parents,
                     None if np.allclose(scale, 1.0) else scale, stage.custom_ops(prim))


def roll_shot(input_path, ball_path, output_path, radius=None, disabled=None, contact=None,
              normals=None, ground=None, tolerance=None):
    """Roll the ball at ``ball_path`` and write the result as a layer over the input.

    radius: stage units, or None to read a ``UsdGeom.Sphere``'s radius. disabled: a
    function from the frame array to a bool mask of frames whose step is switched off.
    contact, normals: optional per-frame ground contact flags and normals (the ground
    tools provide them); normals default to the stage's up axis. ground: path of a
    UsdGeom.Mesh whose limit surface gives both instead (see
    :func:`palooza.shot.ground.ball_contact`; ``tolerance`` is its air-time gap).
    Returns the track and the (N, 4) orientations.
    """
    shot = stage.open_stage(input_path)
    info = stage.stage_info(shot)
    track = read_ball(shot, ball_path, radius)
    if ground is not None:
        normals, contact, _ = ball_contact(Ground(shot, ground), track.frames, track.positions,
                                           track.radius, tolerance)
    enabled = None if disabled is None else ~disabled(track.frames)
    q = rolling.roll(track.positions, track.radius, normals=info.up if normals is None else normals,
                     enabled=enabled, start=track.start, contact=contact)
    with layer.override_stage(input_path, output_path) as out:
        prim = out.OverridePrim(ball_path)
        if not prim.IsA(UsdGeom.Xformable):
            raise PaloozaError(f"{ball_path} is not Xformable")
        layer.author_world_pose(prim, track.frames, track.positions, q, track.parents,
                                track.scale, keep=track.custom)
    return track, q
