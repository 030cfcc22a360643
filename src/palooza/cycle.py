"""Walk cycles linked to a character's speed, and blocking retimed to a cycle (the talk, §2).

A cycle of ``cycle_length`` frames has a known ``stride``: the distance the character
travels during one full cycle (two steps, left and right). Its natural speed is
``stride / cycle_length`` per frame. :func:`cycle_frames` drives the cycle from the
distance travelled; :func:`retime` is the converse, moving a keyed path at that speed.
"""

import numpy as np
from numpy.typing import ArrayLike

from palooza import limits
from palooza.errors import PaloozaError
from palooza.geometry.path import (
    ArcLength,
    check_directions,
    check_positions,
    check_positive,
    ground_steps,
    still_threshold,
)

__all__ = ["cycle_frames", "retime"]


def cycle_frames(positions: ArrayLike, stride: float, cycle_length: float,
                 normals: ArrayLike | None = None, facing: ArrayLike | None = None,
                 start: float = 0.0, wrap: bool = True) -> np.ndarray:
    """The cycle frame to show on each shot frame: distance travelled, converted to time.

    Each frame advances the cycle by ``|t| * cycle_length / stride``, where ``t`` is the
    frame's displacement along the ground, so the feet keep pace with the character at
    any speed: the cycle stops when the character stops and runs backwards when it moves
    against the way it faces.

    positions: (N, 3) character root per frame, world space.
    stride: distance travelled in one full cycle (two steps), stage units.
    cycle_length: frames in one full cycle.
    normals: ground normals (3,) or (N, 3); only displacement along the ground counts
        (bobbing and jumps do not advance the cycle). None: the whole displacement.
    facing: the character's forward direction per frame, (3,) or (N, 3); a frame whose
        displacement points against it runs the cycle backwards. None: always forwards
        (a character aimed along its path, :func:`palooza.orient.aim`).
    start: cycle frame shown on frame 0.
    wrap: return frames in [0, cycle_length) (the frame of a looping cycle to show);
        False gives the unwrapped, continuous cycle time.

    Returns (N,) cycle frames.
    """
    p = check_positions(positions)
    stride = check_positive(stride, "stride")
    cycle_length = check_positive(cycle_length, "cycle_length")
    n = len(p)
    t = ground_steps(p, None if normals is None else check_directions(normals, n, "normals"))
    distance = np.linalg.norm(t, axis=1)
    if facing is not None:
        f = check_directions(facing, n, "facing")
        distance = np.where(np.einsum("ij,ij->i", t, f) < 0.0, -distance, distance)
    if not np.isfinite(start):
        raise PaloozaError(f"start must be a finite cycle frame (got {start!r})")
    rate = cycle_length / stride
    if not np.isfinite(rate):
        raise PaloozaError(f"stride {stride!r} is too small for a cycle of {cycle_length:g} "
                           "frames (the cycle frames per unit of distance overflow)")
    phase = float(start) + np.cumsum(distance) * rate
    return np.mod(phase, cycle_length) if wrap else phase


def _runs(still):
    """(start, stop, is_still) for the maximal runs of equal flags in ``still`` (steps)."""
    edges = np.flatnonzero(np.diff(still.astype(np.int8))) + 1
    starts = np.concatenate(([0], edges))
    stops = np.concatenate((edges, [len(still)]))
    return starts, stops, still[starts]


def _move_timing(length, speed, ease):
    """Duration, ease time and cruise speed of one move of ``length``.

    Without ease the move takes ``length / speed`` frames at ``speed``. With ease the speed
    ramps up and down over ``ease`` frames (lengthened so the move ends on a whole frame);
    a move too short to reach ``speed`` ramps straight up and down at a lower peak.
    """
    if ease == 0.0:
        return length / speed, 0.0, speed
    duration = np.ceil(length / speed + ease - 1e-9)
    ramp = duration - length / speed
    if length >= speed * ramp:
        return duration, ramp, speed
    duration = max(np.ceil(2.0 * length / speed - 1e-9), 1.0)  # a whole frame at least
    return duration, 0.5 * duration, length / (0.5 * duration)


def _eased_distance(tau, duration, ramp, cruise, length):
    """Distance covered ``tau`` frames into a move; speed ramps with smoothstep 3x^2 - 2x^3."""
    tau = np.clip(tau, 0.0, duration)
    if ramp == 0.0:
        return np.minimum(cruise * tau, length)

    def ramped(x):
        x = np.clip(x / ramp, 0.0, 1.0)
        return cruise * ramp * (x**3 - 0.5 * x**4)

    middle = 0.5 * cruise * ramp + cruise * (tau - ramp)
    up = ramped(tau)
    down = length - ramped(duration - tau)
    return np.where(tau < ramp, up, np.where(tau > duration - ramp, down, middle))


def retime(positions: ArrayLike, stride: float, cycle_length: float, ease: float = 0.0,
           min_speed: float | None = None) -> np.ndarray:
    """Source times that move a keyed (blocking) path at the cycle's natural speed.

    The converse of :func:`cycle_frames` (the talk, section 2): the path through
    ``positions`` (PCHIP per component, :func:`palooza.geometry.path.keyed_curve`) is
    reparametrised by arc length so the character covers exactly ``stride / cycle_length``
    per output frame along it. Holds in the blocking (runs of frames that do not move)
    are kept, with their length in frames; each move between holds is retimed.

    positions: (N, 3) keyed path at source frames 0..N-1.
    stride, cycle_length: the cycle (see the module docstring).
    ease: frames over which each move accelerates from rest at its start and slows to
        rest at its stop (speed follows smoothstep); 0 moves at full speed throughout,
        and the one step that arrives at a stop is then shorter than the others.
    min_speed: a source frame moving less than this is part of a hold; default 1e-9 of
        the path's extent (exact holds).

    Returns (M,) fractional source frames, one per output frame 0..M-1; the output length
    follows from the path length (``M - 1`` is the retimed duration rounded up).
    """
    p = check_positions(positions)
    speed = check_positive(stride, "stride") / check_positive(cycle_length, "cycle_length")
    if not (np.isfinite(ease) and ease >= 0.0):
        raise PaloozaError(f"ease must be a finite number of frames >= 0 (got {ease!r})")
    if len(p) == 1:
        return np.zeros(1)
    path = ArcLength(p)
    keys = path.length(np.arange(len(p), dtype=float))
    still = np.diff(keys) <= still_threshold(p, min_speed)
    starts, stops, holds = _runs(still)
    timings = [(stop - start, 0.0, 0.0) if hold else
               _move_timing(keys[stop] - keys[start], speed, float(ease))
               for start, stop, hold in zip(starts, stops, holds, strict=True)]
    durations = np.array([t[0] for t in timings])
    begin = np.concatenate(([0.0], np.cumsum(durations)))
    limits.require(begin[-1] * limits.BYTES_PER_FRAME,
                   f"stride {stride:g} over cycle_length {cycle_length:g} "
                   f"({begin[-1]:.3g} retimed frames)")
    frames = np.arange(int(np.ceil(begin[-1] - 1e-9)) + 1, dtype=float)
    piece = np.clip(np.searchsorted(begin, frames, side="right") - 1, 0, len(durations) - 1)
    source = np.empty_like(frames)
    for j, (duration, ramp, cruise) in enumerate(timings):
        mine = piece == j
        tau = frames[mine] - begin[j]
        if holds[j]:
            source[mine] = starts[j] + np.minimum(tau, duration)
        else:
            length = keys[stops[j]] - keys[starts[j]]
            s = keys[starts[j]] + _eased_distance(tau, duration, ramp, cruise, length)
            source[mine] = np.clip(path.time_at(s), starts[j], stops[j])
    return source
