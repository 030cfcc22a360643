"""A procedural walk cycle: two feet alternating stance and swing, in the character's frame.

A reference cycle for measuring foot sliding and for the demo: during stance a foot is
planted, i.e. it moves backwards at exactly ``stride / cycle_length`` per cycle frame.
"""

import numpy as np
from numpy.typing import ArrayLike

from palooza.errors import PaloozaError
from palooza.geometry.path import check_positive

__all__ = ["feet", "stance_slide"]


def feet(phase: ArrayLike, stride: float, cycle_length: float, duty: float = 0.6,
         width: float = 0.2, lift: float = 0.1, forward: ArrayLike = (0, 0, 1),
         up: ArrayLike = (0, 1, 0)) -> tuple[np.ndarray, np.ndarray]:
    """Left and right foot positions in the character's frame at cycle frames ``phase``.

    Each foot is in stance for the first ``duty`` of its cycle: it slides from
    ``duty * stride / 2`` ahead of the root to as far behind, linearly, so a root moving
    at the natural speed ``stride / cycle_length`` keeps it still in the world. It then
    swings forward (smoothstep along ``forward``, a sine arc of height ``lift * stride``
    along ``up``). The right foot runs half a cycle after the left.

    phase: (N,) cycle frames (any real numbers; the cycle repeats). Pass the unwrapped
        phase (``cycle_frames(..., wrap=False)``) for the stance numbers to count steps.
    stride: distance travelled in one full cycle (two steps). cycle_length: its frames.
    duty: fraction of the cycle a foot is planted, in (0.5, 1) for a walk (double support).
    width: distance between the feet, as a fraction of the stride.
    lift: swing height, as a fraction of the stride.
    forward, up: the character's perpendicular unit axes; the left foot is on the
        ``up x forward`` side.

    Returns ``(positions, step)``: (N, 2, 3) local positions (left, right) and (N, 2)
    ints, the number of the foot's current stance (cycles since cycle frame 0; two frames
    with the same number are in the same stance) or -1 while it swings.
    """
    stride = check_positive(stride, "stride")
    cycle_length = check_positive(cycle_length, "cycle_length")
    if not 0.0 < duty < 1.0:
        raise PaloozaError(f"duty must be in (0, 1) (got {duty!r})")
    f = np.asarray(forward, dtype=float)
    u = np.asarray(up, dtype=float)
    side = np.cross(u, f)
    count = np.asarray(phase, dtype=float)[:, None] / cycle_length + [0.0, 0.5]
    cycle = np.mod(count, 1.0)
    stance = cycle < duty
    swing = np.clip((cycle - duty) / (1.0 - duty), 0.0, 1.0)
    ahead = np.where(stance, 0.5 * duty - cycle,
                     duty * (3.0 * swing**2 - 2.0 * swing**3 - 0.5)) * stride
    height = np.where(stance, 0.0, lift * stride * np.sin(np.pi * swing))
    lateral = np.array([0.5, -0.5]) * width * stride
    positions = (ahead[..., None] * f + height[..., None] * u + lateral[:, None] * side)
    step = np.where(stance, np.floor(count).astype(int), -1)
    return positions, step


def stance_slide(world_feet: np.ndarray, step: np.ndarray) -> float:
    """Largest world-space distance a foot moves during one stance, over all stances.

    world_feet: (N, 2, 3) world positions of the feet per frame; step: (N, 2) stance
    numbers from :func:`feet` (-1 in swing). Each stance is measured from its first frame.
    """
    worst = 0.0
    for foot in range(world_feet.shape[1]):
        for k in np.unique(step[:, foot][step[:, foot] >= 0]):
            frames = np.flatnonzero(step[:, foot] == k)
            moved = np.linalg.norm(world_feet[frames, foot] - world_feet[frames[0], foot], axis=1)
            worst = max(worst, float(moved.max()))
    return worst
