"""Paths sampled once per frame: input checks, ground steps, arc-length parametrisation.

Shared by :mod:`palooza.orient` and :mod:`palooza.cycle`; positions are (N, 3) world-space
samples at frames 0..N-1.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from palooza import limits
from palooza.errors import PaloozaError

# Gauss-Legendre rule on [0, 1]: exact for polynomials of degree 15 on each sub-interval.
_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
_GL_X = 0.5 * (_GL_X + 1.0)
_GL_W = 0.5 * _GL_W


Floats = NDArray[np.float64]


def check_positions(positions: ArrayLike) -> Floats:
    """(N, 3) float array of finite positions within palooza's coordinate range
    (:data:`palooza.limits.MAX_COORDINATE`), N >= 1, or a PaloozaError."""
    p = np.asarray(positions, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3 or len(p) == 0:
        raise PaloozaError(f"positions has shape {p.shape}, expected (N, 3) with N >= 1")
    bad = ~np.isfinite(p).all(axis=1)
    if bad.any():
        raise PaloozaError(f"positions are not finite at frame index {int(np.argmax(bad))}")
    return limits.check_coordinates(p, "positions", "position", np.arange(len(p)))


def check_directions(value: ArrayLike, n: int, name: str) -> Floats:
    """Unit (n, 3) directions from one (3,) or per-frame (n, 3) vectors, or a PaloozaError."""
    arr = np.asarray(value, dtype=float)
    try:
        arr = np.array(np.broadcast_to(arr, (n, 3)))
    except ValueError:
        raise PaloozaError(f"{name} has shape {arr.shape}, expected (3,) or ({n}, 3)") from None
    length = np.linalg.norm(arr, axis=1)
    if not np.all(np.isfinite(length) & (length > 0.0)):
        raise PaloozaError(f"{name} must be finite and non-zero")
    return arr / length[:, None]


def check_positive(value: float, name: str) -> float:
    """A finite number > 0, or a PaloozaError."""
    v = float(value)
    if not (np.isfinite(v) and v > 0.0):
        raise PaloozaError(f"{name} must be a positive number (got {value!r})")
    return v


def ground_steps(positions: Floats, normals: Floats | None = None) -> Floats:
    """Per-frame displacement (N, 3) along the ground: ``p[i] - p[i-1]`` minus its part
    along the unit ``normals[i]`` (the whole displacement when ``normals`` is None).
    Row 0 is zero."""
    d = np.zeros_like(positions)
    d[1:] = positions[1:] - positions[:-1]
    if normals is None:
        return d
    return d - np.einsum("ij,ij->i", d, normals)[:, None] * normals


def still_threshold(positions: ArrayLike, min_speed: float | None) -> float:
    """Step length at or below which a frame counts as still: ``min_speed`` if given, else
    1e-9 of the path's extent (only exact holds and round-off)."""
    if min_speed is not None:
        if not (np.isfinite(min_speed) and min_speed >= 0.0):
            raise PaloozaError(f"min_speed must be a finite number >= 0 (got {min_speed!r})")
        return float(min_speed)
    return 1e-9 * float(np.ptp(positions, axis=0).max())


def keyed_curve(positions: Floats) -> Any:
    """The keyed path through ``positions`` as a function of (fractional) frame.

    Piecewise-cubic Hermite interpolation per component (PCHIP, Fritsch & Carlson 1980):
    C1, passes through every key, never overshoots, and holds (repeated keys) stay still.
    Frames (any shape) -> positions (that shape + (3,)): a scipy PchipInterpolator (scipy
    has no type stubs, so Any), or for a single key a constant function.
    """
    n = len(positions)
    if n == 1:
        return lambda t: np.broadcast_to(positions[0], np.shape(t) + (3,))
    from scipy.interpolate import PchipInterpolator  # only here: the checks above load fast

    return PchipInterpolator(np.arange(n, dtype=float), positions, axis=0)


class ArcLength:
    """Arc length s(t) of the keyed path (:func:`keyed_curve`) and its inverse t(s).

    The length is integrated with 8-point Gauss-Legendre on ``samples`` sub-intervals of
    every frame (the speed is smooth inside a frame); ``time_at`` inverts it with Newton
    steps on s(t) - s safeguarded by bisection, converging to round-off.
    """

    def __init__(self, positions: Floats, samples: int = 8) -> None:
        self.positions = positions
        self.curve = keyed_curve(positions)
        n = len(positions)
        self.knots = np.linspace(0.0, n - 1.0, (n - 1) * samples + 1)
        if n > 1:
            self._velocity = self.curve.derivative()
        pieces = self._integral(self.knots[:-1], self.knots[1:])
        self.table = np.concatenate(([0.0], np.cumsum(pieces)))

    @property
    def total(self) -> float:
        """Length of the whole path."""
        return float(self.table[-1])

    def speed(self, t: ArrayLike) -> Floats:
        """|C'(t)| at frames ``t``."""
        return np.linalg.norm(self._velocity(t), axis=-1)

    def _integral(self, a: Floats, b: Floats) -> Floats:
        if len(self.positions) == 1:
            return np.zeros(np.shape(a))
        t = a[:, None] + (b - a)[:, None] * _GL_X
        return (b - a) * (self.speed(t) @ _GL_W)

    def length(self, t: ArrayLike) -> Floats:
        """Arc length from frame 0 to frames ``t`` (array)."""
        frames = np.clip(np.asarray(t, dtype=float), self.knots[0], self.knots[-1])
        j = np.clip(np.searchsorted(self.knots, frames, side="right") - 1, 0, len(self.knots) - 1)
        return self.table[j] + self._integral(self.knots[j], frames)

    def time_at(self, s: ArrayLike, iterations: int = 60) -> Floats:
        """Frames t with arc length ``s`` (array, clipped to [0, total])."""
        length = np.clip(np.asarray(s, dtype=float), 0.0, self.total)
        if len(self.positions) == 1:
            return np.zeros_like(length)
        j = np.clip(np.searchsorted(self.table, length, side="left") - 1, 0, len(self.knots) - 2)
        lo, hi = self.knots[j], self.knots[j + 1]
        t = np.interp(length, self.table, self.knots)
        tol = 1e-14 * max(self.total, 1.0)
        for _ in range(iterations):
            f = self.length(t) - length
            done = np.abs(f) <= tol
            if done.all():
                break
            lo = np.where(f < 0.0, t, lo)
            hi = np.where(f > 0.0, t, hi)
            v = self.speed(t)
            newton = t - f / np.where(v > 0.0, v, np.inf)
            inside = (newton > lo) & (newton < hi) & (v > 0.0)
            t = np.where(done, t, np.where(inside, newton, 0.5 * (lo + hi)))
        return t
