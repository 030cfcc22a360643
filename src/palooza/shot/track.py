"""Reading a prim's animated world pose on every frame, for the path commands.

Shared by ``palooza orient``, ``palooza cycle`` and ``palooza retime``. As for the roll,
the animator's custom ops (``xformOp:*:custom``) are left out and kept on top.
"""

from dataclasses import dataclass

import numpy as np

from palooza.shot.rig import world_rotations
from palooza.usd import stage


@dataclass
class Track:
    """A prim's sampled world pose: times, origins, rotations (w, x, y, z), parent
    matrices (USD row-vector convention), the local scale to keep (None if unit) and
    the names of its custom ops."""

    frames: np.ndarray
    positions: np.ndarray
    rotations: np.ndarray
    parents: np.ndarray
    scale: np.ndarray | None
    custom: list[str]


def read_track(shot_stage, prim_path, frames=None):
    """Sample the prim at ``prim_path`` on ``frames`` (default: every frame it is animated)."""
    prim = stage.require_prim(shot_stage, prim_path)
    if frames is None:
        frames = stage.frame_range(prim)
    matrices = stage.procedural_matrices(prim, frames)
    parents = stage.parent_matrices(prim, frames)
    scale = np.linalg.norm((matrices[0] @ np.linalg.inv(parents[0]))[:3, :3], axis=1)
    return Track(frames, stage.world_positions(prim, frames, matrices),
                 world_rotations(matrices), parents,
                 None if np.allclose(scale, 1.0) else scale, stage.custom_ops(prim))
