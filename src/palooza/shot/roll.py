"""Roll a shot's ball: ``palooza roll`` as a function."""

import numpy as np

from palooza import rolling
from palooza.errors import PaloozaError
from palooza.shot.ground import Ground, ball_contact
from palooza.shot.track import read_track, write_pose
from palooza.usd import stage


def read_ball(shot_stage, ball_path, radius=None):
    """The ball's :class:`~palooza.shot.track.Track` on every frame of its animation and
    its (N,) radius: ``radius`` if given, else the ``UsdGeom.Sphere``'s world radius."""
    track = read_track(shot_stage, ball_path)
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
    track, radii = read_ball(shot, ball_path, radius)
    if ground is not None:
        normals, contact, _ = ball_contact(Ground(shot, ground), track.frames, track.positions,
                                           radii, tolerance)
    enabled = None if disabled is None else ~disabled(track.frames)
    q = rolling.roll(track.positions, radii, normals=info.up if normals is None else normals,
                     enabled=enabled, start=track.rotations[0], contact=contact)
    write_pose(input_path, output_path, ball_path, track, track.positions, q)
    return track, q
