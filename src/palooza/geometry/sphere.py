"""Points on spheres: two-angle coordinates in a frame, and projection onto a sphere."""

import numpy as np
from numpy.typing import ArrayLike

from palooza.errors import PaloozaError


def frame_axes(up: ArrayLike, forward: ArrayLike
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Right-handed orthonormal (right, up, forward) from an up axis and a forward hint."""
    axis = np.asarray(up, dtype=float)
    unit_up = axis / np.linalg.norm(axis)
    hint = np.asarray(forward, dtype=float)
    side = hint - np.dot(hint, unit_up) * unit_up
    norm = np.linalg.norm(side)
    if norm < 1e-12:
        raise PaloozaError("forward axis must not be parallel to the up axis")
    ahead = side / norm
    return np.cross(unit_up, ahead), unit_up, ahead


def direction(azimuth: ArrayLike, elevation: ArrayLike, up: ArrayLike = (0, 1, 0),
              forward: ArrayLike = (0, 0, 1)) -> np.ndarray:
    """Unit vectors (..., 3) at ``azimuth`` (about ``up``, from ``forward`` toward the
    right-handed side axis ``up x forward``) and ``elevation`` (from the equator toward
    ``up``), radians."""
    right, up, fwd = frame_axes(up, forward)
    az = np.asarray(azimuth, dtype=float)[..., None]
    el = np.asarray(elevation, dtype=float)[..., None]
    return np.cos(el) * (np.cos(az) * fwd + np.sin(az) * right) + np.sin(el) * up


def angles(vectors: ArrayLike, up: ArrayLike = (0, 1, 0),
           forward: ArrayLike = (0, 0, 1)) -> tuple[np.ndarray, np.ndarray]:
    """(azimuth, elevation) of (..., 3) vectors; the inverse of :func:`direction`."""
    right, up, fwd = frame_axes(up, forward)
    v = np.asarray(vectors, dtype=float)
    v = v / np.linalg.norm(v, axis=-1, keepdims=True)
    azimuth = np.arctan2(v @ right, v @ fwd)
    elevation = np.arcsin(np.clip(v @ up, -1.0, 1.0))
    return azimuth, elevation


def project(points: ArrayLike, centres: ArrayLike, radius: ArrayLike) -> np.ndarray:
    """Closest points on spheres (``centres``, ``radius``) to ``points`` (broadcast)."""
    offset = np.asarray(points, dtype=float) - np.asarray(centres, dtype=float)
    length = np.linalg.norm(offset, axis=-1, keepdims=True)
    if np.any(length < 1e-12):
        raise PaloozaError("cannot project a target that sits at the ball's centre")
    return np.asarray(centres, dtype=float) + np.asarray(radius, dtype=float)[..., None] * (
        offset / length
    )
