"""Reading a prim's animated world pose on every frame, for the path commands.

Shared by ``palooza orient``, ``palooza cycle`` and ``palooza retime``.
"""

from dataclasses import dataclass

import numpy as np

from palooza.geometry import quaternion
from palooza.usd import stage


@dataclass
class Track:
    """A prim's sampled world pose: times, origins, rotations (w, x, y, z), parent
    matrices (USD row-vector convention) and the local scale to keep (None if unit)."""

    frames: np.ndarray
    positions: np.ndarray
    rotations: np.ndarray
    parents: np.ndarray
    scale: np.ndarray | None


def world_rotations(prim, times):
    """(N, 4) world rotations of ``prim`` at ``times`` (scale removed)."""
    m = stage.world_matrices(prim, times)[:, :3, :3]
    m = np.swapaxes(m / np.linalg.norm(m, axis=2, keepdims=True), 1, 2)
    return np.array([quaternion.from_matrix(r) for r in m])


def read_track(shot_stage, prim_path, frames=None):
    """Sample the prim at ``prim_path`` on ``frames`` (default: every frame it is animated)."""
    prim = stage.require_prim(shot_stage, prim_path)
    if frames is None:
        frames = stage.frame_range(prim)
    positions = stage.world_positions(prim, frames)
    parents = stage.parent_matrices(prim, frames)
    local = stage.world_matrices(prim, frames[:1])[0] @ np.linalg.inv(parents[0])
    scale = np.linalg.norm(local[:3, :3], axis=1)
    return Track(frames, positions, world_rotations(prim, frames), parents,
                 None if np.allclose(scale, 1.0) else scale)
