"""Auto-orientation of a character along its path (the talk, section 2).

The motion that rolls the ball also aims the character: its forward axis follows the
velocity and its up axis the ground normal, so an animator moves it freely and it faces
where it goes.
"""

import numpy as np
from scipy.ndimage import gaussian_filter1d

from palooza import limits
from palooza.errors import PaloozaError
from palooza.geometry import frames
from palooza.geometry import quaternion as quat
from palooza.geometry.path import check_directions, check_positions, ground_steps, still_threshold

__all__ = ["aim"]

# Narrower Gaussians weigh the centre frame alone (and underflow scipy's kernel).
MIN_SMOOTHING = 1e-3


def _rest_axes(forward, up):
    f = check_directions(forward, 1, "forward")[0]
    u = check_directions(up, 1, "up")[0]
    if abs(np.dot(f, u)) > 1e-6:
        shown = [f"({', '.join(f'{x:.6g}' for x in v)})" for v in (f, u)]
        raise PaloozaError(f"forward {shown[0]} and up {shown[1]} must be perpendicular")
    return f, u


def _hold(directions, moving, fallback):
    """Each frame's direction, or the last moving frame's where not moving (the first
    moving frame's before any motion; ``fallback`` if nothing moves)."""
    if not moving.any():
        return np.tile(fallback, (len(directions), 1))
    index = np.where(moving, np.arange(len(moving)), -1)
    index = np.maximum.accumulate(index)
    index[index < 0] = int(np.argmax(moving))
    return directions[index]


def aim(positions, normals=None, forward=(0, 0, 1), up=(0, 1, 0), min_speed=None,
        smoothing=0.0):
    """World orientation of a character that faces along its motion (the talk, section 2).

    On each frame the character's ``forward`` axis is aligned with the velocity
    Vp = p[i] - p[i-1] (frame 0 uses frame 1's velocity, so the character starts facing
    where it goes); the twist about Vp is resolved so its ``up`` axis is as close to the
    ground normal as possible.

    positions: (N, 3) character root per frame, world space.
    normals: ground normal under the character, (3,) or (N, 3). The character aims in the
        tangent plane: only the part of Vp along the ground counts, and its up axis is
        exactly the normal. Motion along the normal (jumps, bounces, vertical moves)
        therefore never tips it over: with no tangential motion it holds its heading.
    normals=None: no ground. Forward follows the full 3-D velocity and the up axis is
        carried from frame to frame by the rotation about Vp[i-1] x Vp[i] (the talk's
        cross product of the current and previous velocity): a rotation-minimising frame
        that never flips at inflections and keeps its up on straight runs. It starts from
        ``up``; the character pitches with climbs and dives.
    forward, up: the character's perpendicular forward and up axes at rest, in its own
        frame; ``up`` is also the world direction it stands along at rest.
    min_speed: frames moving less than this (stage units per frame, along the ground)
        hold the previous heading instead of spinning toward noise; default 1e-9 of the
        path's extent, so only exact holds hold.
    smoothing: standard deviation, in frames, of a centred Gaussian applied to the
        velocity before aiming. It damps jitter; being centred it rounds corners over
        about ``smoothing`` frames without delaying them (0, the default, is off).

    Returns (N, 4) unit quaternions (w, x, y, z): world rotations from the rest pose.
    """
    p = check_positions(positions)
    n = len(p)
    rest_f, rest_u = _rest_axes(forward, up)
    if not (np.isfinite(smoothing) and smoothing >= 0.0):
        raise PaloozaError(f"smoothing must be a finite number >= 0 (got {smoothing!r})")
    nrm = None if normals is None else check_directions(normals, n, "normals")
    d = ground_steps(p, None)
    if n > 1:
        d[0] = d[1]
    if smoothing >= MIN_SMOOTHING:
        # scipy's kernel spans 4 standard deviations each side and each line is padded
        # by it: float64 weights plus a padded line buffer, besides the (n, 3) arrays.
        width = 8.0 * smoothing + 1.0
        limits.require((2 * width + 12 * n) * 8,
                       f"smoothing {smoothing:g} (a {width:.3g}-frame Gaussian kernel)")
        d = gaussian_filter1d(d, smoothing, axis=0, mode="nearest")
    if nrm is not None:
        d -= np.einsum("ij,ij->i", d, nrm)[:, None] * nrm
    speed = np.linalg.norm(d, axis=1)
    moving = speed > still_threshold(p, min_speed)
    heading = _hold(d / np.where(moving, speed, 1.0)[:, None], moving, rest_f)
    if nrm is None:
        return frames.aim_frames(heading, frames.transport(heading, rest_u), rest_f, rest_u)
    # A held heading is re-laid on the current ground so the character stays upright;
    # one parallel to the normal (a held heading on a wall) takes the rest forward's.
    flat = heading - np.einsum("ij,ij->i", heading, nrm)[:, None] * nrm
    lost = np.linalg.norm(flat, axis=1) < 1e-9
    flat[lost] = quat.rotate(quat.between(np.broadcast_to(rest_u, nrm[lost].shape), nrm[lost]),
                             rest_f)
    flat /= np.linalg.norm(flat, axis=1)[:, None]
    return frames.aim_frames(flat, nrm, rest_f, rest_u)
