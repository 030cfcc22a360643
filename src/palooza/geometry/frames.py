"""Character frames as quaternions: aiming rest axes at a direction, parallel transport.

Shared by the path tools (:mod:`palooza.orient`); (w, x, y, z) quaternions, world space.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from palooza.geometry import quaternion as quat


def _unit(v: NDArray[np.float64]) -> NDArray[np.float64]:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def aim_frames(forward: ArrayLike, up: NDArray[np.float64], rest_forward: ArrayLike,
               rest_up: ArrayLike) -> NDArray[np.float64]:
    """Rotations taking a character's rest axes onto world ``forward`` and ``up``.

    forward: (N, 3) unit directions the rest forward axis is turned onto exactly.
    up: (N, 3) directions the rest up axis is turned as close to as possible (only its
    part perpendicular to ``forward`` counts; it must not be parallel to ``forward``).
    rest_forward, rest_up: (3,) perpendicular unit axes of the character at rest.
    Returns (N, 4) unit quaternions: the shortest turn of ``rest_forward`` onto
    ``forward``, then the twist about ``forward`` that brings the up axis closest to ``up``.
    """
    forward = np.asarray(forward, dtype=float)
    swing = quat.between(np.broadcast_to(rest_forward, forward.shape), forward)
    turned_up = quat.rotate(swing, rest_up)
    target = _unit(up - np.einsum("ij,ij->i", up, forward)[:, None] * forward)
    twist = np.arctan2(np.einsum("ij,ij->i", np.cross(turned_up, target), forward),
                       np.einsum("ij,ij->i", turned_up, target))
    return quat.normalize(quat.multiply(quat.from_axis_angle(forward, twist), swing))


def transport(tangents: ArrayLike, up: NDArray[np.float64]) -> NDArray[np.float64]:
    """Parallel transport of ``up`` along a sequence of unit ``tangents`` (N, 3).

    Each step turns the previous vector by the shortest rotation from tangent i-1 to
    tangent i, about ``t[i-1] x t[i]`` (a discrete rotation-minimising frame, the
    "rotation method" of Bloomenthal 1990 / Wang et al. 2008): the vector never flips at
    inflections and is carried unchanged along straight runs. An exact reversal (no
    shortest rotation exists) turns half a turn about ``up``'s part perpendicular to the
    tangent, so the character turns round rather than over. ``up`` (3,) gives frame 0,
    after removing its part along ``tangents[0]`` (it must not be parallel to it).
    Returns (N, 3) unit vectors perpendicular to the tangents.
    """
    tangents = np.asarray(tangents, dtype=float)
    n = len(tangents)
    steps = np.tile(quat.IDENTITY, (n, 1))
    steps[1:] = quat.between(tangents[:-1], tangents[1:])
    back = np.flatnonzero(np.einsum("ij,ij->i", tangents[:-1], tangents[1:]) < -1.0 + 1e-12)
    if len(back):
        t = tangents[back]
        axis = up - (t @ up)[:, None] * t
        upright = np.linalg.norm(axis, axis=1) > 1e-9
        back, axis = back[upright], _unit(axis[upright])
        steps[back + 1] = quat.from_axis_angle(axis, np.full(len(back), np.pi))
    turns = quat.chain(steps)
    first = _unit(up - np.dot(up, tangents[0]) * tangents[0])
    return _unit(quat.rotate(turns, first))
