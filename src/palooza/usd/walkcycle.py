"""The procedural walk cycle (:mod:`palooza.walkcycle`) written as a USD cycle asset.

A ``WalkCycle`` Xform with ``LeftFoot`` and ``RightFoot`` children whose translations are
sampled on cycle frames 0..cycle_length; reference it on a character and ``palooza
cycle`` plays it with value clips.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import TypeVar

import numpy as np
from pxr import Gf, Usd, UsdGeom

from palooza import walkcycle
from palooza.errors import PaloozaError
from palooza.io.atomic import atomic_path

FEET = ("LeftFoot", "RightFoot")
PathT = TypeVar("PathT", bound=str | os.PathLike[str])


def write_walk_cycle(path: PathT, stride: float, cycle_length: float, up_axis: str = "Y",
                     forward: Sequence[float] = (0, 0, 1), ground: float = 0.0,
                     **shape: float) -> PathT:
    """Write the cycle to ``path`` (.usda/.usdc) with one sample per cycle frame; returns it.

    up_axis: "Y" or "Z", the asset's upAxis and the feet's up; forward: the character's
    forward axis (perpendicular to up); ground: height of the planted feet along up,
    relative to the character's root; shape: ``duty``, ``width``, ``lift`` of
    :func:`palooza.walkcycle.feet`. The asset spans startTimeCode 0 to endTimeCode
    ``cycle_length``; the foot size is a tenth of the stride.
    """
    if int(cycle_length) != cycle_length or cycle_length < 1:
        raise PaloozaError(f"cycle_length must be a whole number of frames (got {cycle_length})")
    up = {"Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}[up_axis]
    phase = np.arange(int(cycle_length) + 1, dtype=float)
    feet, _ = walkcycle.feet(phase, stride, cycle_length, forward=forward, up=up, **shape)
    feet = feet + float(ground) * np.asarray(up)
    layer_stage = Usd.Stage.CreateInMemory()
    UsdGeom.SetStageUpAxis(layer_stage, up_axis)
    layer_stage.SetStartTimeCode(0.0)
    layer_stage.SetEndTimeCode(float(cycle_length))
    root = UsdGeom.Xform.Define(layer_stage, "/WalkCycle")
    layer_stage.SetDefaultPrim(root.GetPrim())
    for k, name in enumerate(FEET):
        foot = UsdGeom.Xform.Define(layer_stage, f"/WalkCycle/{name}")
        op = foot.AddTranslateOp()
        for t, p in zip(phase, feet[:, k], strict=True):
            op.Set(Gf.Vec3d(*map(float, p)), Usd.TimeCode(float(t)))
        UsdGeom.Cube.Define(layer_stage, f"/WalkCycle/{name}/Geom").GetSizeAttr().Set(
            0.1 * float(stride))
    with atomic_path(path) as tmp:
        if not layer_stage.GetRootLayer().Export(str(tmp)):
            raise PaloozaError(f"{path}: could not write the cycle asset")
    return path
