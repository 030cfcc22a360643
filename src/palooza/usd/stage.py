"""Reading shots: opening stages, finding prims, sampling animated world transforms.

Time is measured in the stage's time codes; up axis and units come from the stage's
own metadata (``upAxis``, ``timeCodesPerSecond``, ``metersPerUnit``).
"""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Concatenate, ParamSpec, TypeVar

import numpy as np
from numpy.typing import NDArray
from pxr import Sdf, Tf, Usd, UsdGeom

from palooza import limits
from palooza.errors import PaloozaError
from palooza.geometry import quaternion
from palooza.io import progress

P = ParamSpec("P")
R = TypeVar("R")
# Time codes, in order: a list of floats or a float array.
Times = Sequence[float] | NDArray[np.float64]
Matrices = NDArray[np.float64]


@dataclass(frozen=True)
class StageInfo:
    """The stage metadata palooza respects."""

    up: np.ndarray
    up_axis: str
    time_codes_per_second: float
    meters_per_unit: float


def open_layer(path: str | os.PathLike) -> Sdf.Layer:
    """The USD layer in the file at ``path``; bad input if it is missing or unreadable."""
    path = Path(path)
    if not path.is_file():
        raise PaloozaError(f"{path}: no such file")
    try:
        layer = Sdf.Layer.FindOrOpen(str(path))
    except Tf.ErrorException as exc:
        raise PaloozaError(f"{path}: not a readable USD file ({first_line(exc)})") from None
    if layer is None:
        raise PaloozaError(f"{path}: not a readable USD file")
    return layer


def open_stage(path: str | os.PathLike) -> Usd.Stage:
    """Open a USD file read-only in spirit (nothing is ever saved back to it)."""
    layer = open_layer(path)
    try:
        stage = Usd.Stage.Open(layer)
    except Tf.ErrorException as exc:
        raise PaloozaError(f"{path}: cannot open stage ({first_line(exc)})") from None
    return stage


def first_line(exc: BaseException) -> str:
    """The message inside a Tf error: the quoted part after the C++ location."""
    try:
        text = " ".join(str(exc).split())
    except UnicodeDecodeError:  # USD quotes the file's bytes, which need not be UTF-8
        return "its bytes are not text USD can parse"
    _, sep, message = text.rpartition(" : ")
    return (message if sep else text).strip(" '") or type(exc).__name__


def usd_reader(
        read: Callable[Concatenate[Usd.Prim, P], R]) -> Callable[Concatenate[Usd.Prim, P], R]:
    """Decorate a reader of a prim (its first argument): an error USD raises while
    reading it (an unknown xformOp type, say) is bad input naming the prim."""

    @functools.wraps(read)
    def reading(prim: Usd.Prim, *args: P.args, **kwargs: P.kwargs) -> R:
        try:
            return read(prim, *args, **kwargs)
        except Tf.ErrorException as exc:
            raise PaloozaError(f"{prim.GetPath()}: {first_line(exc)}") from None

    return reading
def layer_files(stage: Usd.Stage) -> list[str]:
    """Paths of the files of the layers the stage is composed of (what to watch for
    changes); anonymous layers have none."""
    return sorted({layer.realPath for layer in stage.GetUsedLayers() if layer.realPath})


def stage_info(stage: Usd.Stage) -> StageInfo:
    """Up vector, time codes per second and meters per unit of a stage."""
    axis = UsdGeom.GetStageUpAxis(stage)
    up = np.array([0.0, 0.0, 1.0]) if axis == UsdGeom.Tokens.z else np.array([0.0, 1.0, 0.0])
    return StageInfo(
        up=up,
        up_axis=str(axis),
        time_codes_per_second=float(stage.GetTimeCodesPerSecond()),
        meters_per_unit=float(UsdGeom.GetStageMetersPerUnit(stage)),
    )


def require_prim(stage: Usd.Stage, path: str | Sdf.Path, schema: str | None = "Xformable",
                 what: str | None = None) -> Usd.Prim:
    """The prim at ``path``, which must exist and be of the UsdGeom schema named
    ``schema`` (None: any); ``what`` names it in the error (default "an Xformable")."""
    # Checked first: Sdf.Path() of an ill-formed string prints a warning of its own.
    valid = isinstance(path, Sdf.Path) or Sdf.Path.IsValidPathString(str(path))
    sdf_path = Sdf.Path(str(path)) if valid else Sdf.Path()
    if sdf_path.isEmpty or not sdf_path.IsAbsolutePath():
        raise PaloozaError(f"{path!r} is not an absolute prim path")
    prim = stage.GetPrimAtPath(sdf_path)
    if not prim or not prim.IsValid():
        raise PaloozaError(f"no prim at {path}")
    if schema is not None and not prim.IsA(getattr(UsdGeom, schema)):
        what = what or f"{'an' if schema[0] in 'AEIOU' else 'a'} {schema}"
        raise PaloozaError(f"{path} is a {prim.GetTypeName() or 'typeless prim'}, not {what}")
    return prim


@usd_reader
def transform_times(prim: Usd.Prim) -> list[float]:
    """Sorted time codes at which the prim's world transform is authored.

    The union of the time samples of every xform op on the prim and its ancestors.
    """
    times: set[float] = set()
    p = prim
    while p and not p.IsPseudoRoot():
        xf = UsdGeom.Xformable(p)
        if xf:
            for op in xf.GetOrderedXformOps():
                times.update(op.GetAttr().GetTimeSamples())
        p = p.GetParent()
    return sorted(times)


def frame_range(prim: Usd.Prim) -> NDArray[np.float64]:
    """Every whole frame from the first to the last authored transform sample."""
    times = transform_times(prim)
    if not times:
        raise PaloozaError(f"{prim.GetPath()} has no time samples on its transform")
    first, last = math.floor(times[0]), math.ceil(times[-1])
    limits.require((last - first + 1) * limits.BYTES_PER_FRAME,
                   f"{prim.GetPath()}'s animation from time {first:g} to {last:g} "
                   f"({last - first + 1:g} frames)")
    return np.arange(first, last + 1, dtype=float)


@usd_reader
def world_matrices(prim: Usd.Prim, times: Times) -> Matrices:
    """(N, 4, 4) local-to-world matrices, USD row-vector convention (``p @ M``).

    Bad input where one is not finite or is degenerate (a zero scale flattens the prim,
    so no rotation, normal or inverse exists).
    """
    xf = UsdGeom.Xformable(prim)
    cache = UsdGeom.XformCache()
    out = np.empty((len(times), 4, 4))
    for i, t in enumerate(progress.bar(times, f"reading {prim.GetPath()}")):
        cache.SetTime(Usd.TimeCode(float(t)))
        out[i] = np.array(cache.GetLocalToWorldTransform(xf.GetPrim()))
    limits.check_coordinates(out[:, 3, :3], prim.GetPath(), "position", times)
    limits.check_coordinates(out[:, :3, :3], prim.GetPath(), "transform", times)
    scale = np.abs(out[:, :3, :3]).max(axis=(1, 2))
    flat = ~(np.abs(np.linalg.det(out[:, :3, :3])) > (1e-12 * scale) ** 3)
    if flat.any():
        raise PaloozaError(f"{prim.GetPath()} has a degenerate transform (zero scale) at "
                           f"time {times[int(np.argmax(flat))]:g}")
    return out


CUSTOM_SUFFIX = "custom"


@usd_reader
def custom_ops(prim: Usd.Prim) -> list[str]:
    """Names of the prim's downstream animator ops: ``xformOp:<type>:custom``.

    They compose on top of (inside) palooza's procedural transform and are kept when
    palooza overrides it.
    """
    return [op.GetOpName() for op in UsdGeom.Xformable(prim).GetOrderedXformOps()
            if op.GetOpName().rsplit(":", 1)[-1] == CUSTOM_SUFFIX]


@usd_reader
def procedural_matrices(prim: Usd.Prim, times: Times) -> Matrices:
    """(N, 4, 4) local-to-world matrices of ``prim`` without its custom ops."""
    ops = [op for op in UsdGeom.Xformable(prim).GetOrderedXformOps()
           if op.GetOpName().rsplit(":", 1)[-1] != CUSTOM_SUFFIX]
    if len(ops) == len(UsdGeom.Xformable(prim).GetOrderedXformOps()):
        return world_matrices(prim, times)
    parents = parent_matrices(prim, times)
    out = np.empty((len(times), 4, 4))
    for i, t in enumerate(times):
        local = np.eye(4)
        for op in ops:  # the first op in xformOpOrder is the outermost
            local = np.array(op.GetOpTransform(Usd.TimeCode(float(t)))) @ local
        out[i] = local @ parents[i]
    return out


def parent_matrices(prim: Usd.Prim, times: Times) -> Matrices:
    """(N, 4, 4) parent-to-world matrices of ``prim`` (identity for root prims)."""
    parent = prim.GetParent()
    if not parent or parent.IsPseudoRoot() or not parent.IsA(UsdGeom.Xformable):
        return np.broadcast_to(np.eye(4), (len(times), 4, 4)).copy()
    return world_matrices(parent, times)


def world_rotations(matrices: Matrices) -> NDArray[np.float64]:
    """(N, 4) world orientations (w, x, y, z) of (N, 4, 4) USD matrices, scale removed."""
    rot = matrices[:, :3, :3] / np.linalg.norm(matrices[:, :3, :3], axis=2, keepdims=True)
    return np.array([quaternion.from_matrix(m.T) for m in rot])


def world_positions(prim: Usd.Prim, times: Times,
                    matrices: Matrices | None = None) -> NDArray[np.float64]:
    """(N, 3) world-space origin of ``prim`` at each time (or of the given world
    ``matrices``); NaN is reported as bad input."""
    pos = (world_matrices(prim, times) if matrices is None else matrices)[:, 3, :3]
    bad = ~np.isfinite(pos).all(axis=1)
    if bad.any():
        t = times[int(np.argmax(bad))]
        raise PaloozaError(f"{prim.GetPath()} has a non-finite position at time {t:g}")
    return pos


@usd_reader
def sphere_radii(prim: Usd.Prim, times: Times) -> NDArray[np.float64]:
    """(N,) world-space radius of a ``UsdGeom.Sphere``: its radius times its world scale."""
    sphere = UsdGeom.Sphere(prim)
    if not sphere:
        raise PaloozaError(f"{prim.GetPath()} is not a UsdGeom.Sphere: pass --radius")
    attr = sphere.GetRadiusAttr()
    values = [attr.Get(Usd.TimeCode(float(t))) for t in times]
    if not all(isinstance(v, float | int) for v in values):
        raise PaloozaError(f"{prim.GetPath()}: its radius is not a number "
                           f"({attr.GetTypeName() or 'untyped'})")
    r = np.array(values, dtype=float)
    scale = np.linalg.norm(world_matrices(prim, times)[:, :3, :3], axis=2).mean(axis=1)
    return r * scale
