"""A prim's animated world pose on every frame: read from a shot, written over it.

Shared by the commands that animate a prim's transform (``roll``, ``orient``, ``cycle``,
``retime``). The animator's custom ops (``xformOp:*:custom``) are left out when reading
and kept on top when writing.
"""

from dataclasses import dataclass

import numpy as np
from pxr import UsdGeom

from palooza.errors import PaloozaError
from palooza.usd import layer, stage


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
                 stage.world_rotations(matrices), parents,
                 None if np.allclose(scale, 1.0) else scale, stage.custom_ops(prim))


def write_pose(input_path, output_path, prim_path, track, positions, orientations):
    """Write ``prim_path``'s new world pose over the shot as an override layer, keeping
    its local scale and custom ops from ``track``."""
    with layer.override_stage(input_path, output_path) as out:
        prim = out.OverridePrim(prim_path)
        if not prim.IsA(UsdGeom.Xformable):
            raise PaloozaError(f"{prim_path} is not Xformable")
        layer.author_world_pose(prim, track.frames, positions, orientations, track.parents,
                                track.scale, keep=track.custom)
