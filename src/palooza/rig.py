"""The hamster-ball rig (the talk, section 1): the character rides inside the ball.

The character's root translates in unison with the ball's centre (plus an offset) but
does not roll with it. Surface-constrained guides keep hands and feet on the ball's
inner surface (radius minus shell thickness). Each frame a guide is in one of two
modes: it *rolls* with the ball (fixed in ball space) or *slides* (fixed in character
space, optionally following an animator's target projected onto the shell). A guide is
integrated step by step: the step into frame i moves its direction by the ball's
rotation increment when rolling, or by the character's rotation increment (and the
target's motion) when sliding, so switching modes on any frame never makes it jump.
"""

from dataclasses import dataclass

import numpy as np

from palooza.errors import PaloozaError
from palooza.geometry import quaternion as quat
from palooza.geometry import sphere

__all__ = ["GuideTrack", "follow", "guide", "inner_radius"]


def follow(centres, offset=(0.0, 0.0, 0.0)):
    """Character root positions (N, 3): ball centres plus a constant or per-frame offset."""
    return np.asarray(centres, dtype=float) + np.asarray(offset, dtype=float)


def inner_radius(radius, thickness):
    """Radius of the shell's inner surface; must stay positive."""
    if not (np.isfinite(thickness) and thickness >= 0.0):
        raise PaloozaError(f"shell thickness must be a finite number >= 0 (got {thickness!r})")
    r = np.asarray(radius, dtype=float) - float(thickness)
    if np.any(~np.isfinite(r) | (r <= 0.0)):
        raise PaloozaError(f"shell thickness {thickness:g} leaves no room inside the ball")
    return r


@dataclass
class GuideTrack:
    """A guide's solved motion.

    positions: (N, 3) world points on the inner shell. directions: (N, 3) unit world
    directions from the ball centre. rolls: (N,) the mode per frame. azimuth, elevation:
    (N,) the guide's parameters in its active space (ball space while rolling, character
    space while sliding), converted at every mode switch so the position is continuous.
    """

    positions: np.ndarray
    directions: np.ndarray
    rolls: np.ndarray
    azimuth: np.ndarray
    elevation: np.ndarray


def guide(start, centres, ball, shell, rolls, character=None, targets=None,
          up=(0, 1, 0), forward=(0, 0, 1)):
    """Solve a surface-constrained guide over N frames.

    start: (3,) the guide's world direction from the centre at frame 0 (from two angles
    with :func:`palooza.geometry.sphere.direction`, or a projected target). centres:
    (N, 3) ball centres. ball: (N, 4) ball orientations (e.g. from
    :func:`palooza.rolling.roll`). shell: float or (N,) inner radius. rolls: (N,) bool,
    ``rolls[i]`` is the mode of the step into frame i. character: (N, 4) character
    orientations (identity when None). targets: (N, 3) optional animated world targets:
    while sliding, the guide follows their motion as seen from the centre.
    """
    centres = np.asarray(centres, dtype=float)
    n = len(centres)
    rolls = np.asarray(rolls, dtype=bool)
    if rolls.shape != (n,) or np.shape(ball) != (n, 4):
        raise PaloozaError(f"guide inputs disagree: {n} centres, {np.shape(ball)} ball "
                           f"orientations, {rolls.shape} modes")
    char = np.tile(quat.IDENTITY, (n, 1)) if character is None else np.asarray(character, float)
    slide = _increments(char)
    if targets is not None:
        seen = np.asarray(targets, dtype=float) - centres
        seen /= np.linalg.norm(seen, axis=1, keepdims=True)
        moved = quat.between(seen[:-1], seen[1:])
        slide[1:] = quat.multiply(moved, slide[1:])
    steps = np.where(rolls[:, None], _increments(ball), slide)
    steps[0] = quat.IDENTITY
    start = np.asarray(start, dtype=float)
    start = start / np.linalg.norm(start)
    directions = quat.rotate(quat.chain(steps), start)
    frame = np.where(rolls[:, None], ball, char)
    az, el = sphere.angles(quat.rotate(quat.conjugate(frame), directions), up, forward)
    shell = np.broadcast_to(np.asarray(shell, dtype=float), (n,))
    return GuideTrack(centres + shell[:, None] * directions, directions, rolls, az, el)


def _increments(orientations):
    """World-space rotation from each frame to the next; identity at frame 0."""
    q = np.asarray(orientations, dtype=float)
    inc = np.tile(quat.IDENTITY, (len(q), 1))
    inc[1:] = quat.normalize(quat.multiply(q[1:], quat.conjugate(q[:-1])))
    return inc
