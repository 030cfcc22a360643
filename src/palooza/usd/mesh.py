"""The one reader of ``UsdGeom.Mesh`` prims: polygons for dent pulling and the viewer,
subdivision meshes (:class:`palooza.subdiv.Mesh`) for the limit-surface tools.

Points are read at a time code; topology and tags use their authored (or fallback)
values, as UsdImaging hands them to OpenSubdiv.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, DTypeLike, NDArray
from pxr import Sdf, Usd, UsdGeom, Vt

from palooza import limits, polymesh
from palooza.errors import PaloozaError
from palooza.subdiv.mesh import Mesh
from palooza.usd.stage import Times, require_prim, transform_times, usd_reader, world_matrices


@dataclass(frozen=True)
class Polygons:
    """A mesh prim's polygons at one time: points (n, 3) float64, USD's
    faceVertexCounts (m,) and faceVertexIndices (sum of counts,) as int64, and
    whether its ``orientation`` is leftHanded (clockwise front faces)."""

    points: np.ndarray
    counts: np.ndarray
    indices: np.ndarray
    left_handed: bool


def mesh_schema(prim: Usd.Prim) -> UsdGeom.Mesh:
    """The ``UsdGeom.Mesh`` of ``prim``; bad input if it is not one."""
    if not prim or not prim.IsA(UsdGeom.Mesh):
        raise PaloozaError(f"{prim.GetPath() if prim else prim}: not a UsdGeomMesh")
    return UsdGeom.Mesh(prim)


def _code(time: float | Usd.TimeCode | None) -> Usd.TimeCode:
    return time if isinstance(time, Usd.TimeCode) else (
        Usd.TimeCode.Default() if time is None else Usd.TimeCode(float(time)))


def _read(attr: Usd.Attribute, code: Usd.TimeCode, dtype: DTypeLike) -> NDArray[Any]:
    """``attr``'s value at ``code`` as an array (empty if it has none); bad input when
    the file gave it a type that is not numbers."""
    value = attr.Get(code)
    if value is None:
        return np.zeros(0, dtype)
    try:
        return np.asarray(value, dtype=dtype)
    except (TypeError, ValueError):
        raise PaloozaError(f"{attr.GetPath()} holds {attr.GetTypeName() or 'an unknown type'}"
                           f", not numbers") from None


def _points(mesh: UsdGeom.Mesh, code: Usd.TimeCode) -> NDArray[np.float64]:
    """(n, 3) float64 points of ``mesh`` at ``code``; bad input when there are none or
    a coordinate is not finite or out of range."""
    points = _read(mesh.GetPointsAttr(), code, np.float64)
    if points.size == 0:
        raise PaloozaError(f"{mesh.GetPath()}: mesh has no points")
    return limits.check_coordinates(points.reshape(-1, 3), mesh.GetPath(), "point")


@usd_reader
def polygons(prim: Usd.Prim, time: float | Usd.TimeCode | None = None) -> Polygons:
    """The :class:`Polygons` of a UsdGeomMesh ``prim`` at ``time`` (a time code or
    number; None: the default time). Bad input when it has no points or its polygons
    fail :func:`palooza.polymesh.validate`."""
    mesh, code = mesh_schema(prim), _code(time)
    points = _points(mesh, code)
    counts = _read(mesh.GetFaceVertexCountsAttr(), code, np.int64)
    indices = _read(mesh.GetFaceVertexIndicesAttr(), code, np.int64)
    try:
        points, counts, indices = polymesh.validate(points.reshape(-1, 3), counts, indices)
    except PaloozaError as exc:
        raise PaloozaError(f"{prim.GetPath()}: {exc}") from None
    left = mesh.GetOrientationAttr().Get(code) == UsdGeom.Tokens.leftHanded
    return Polygons(points, counts, indices, bool(left))


@usd_reader
def mesh_arguments(prim: Usd.Prim, time: float | Usd.TimeCode | None = None) -> dict[str, Any]:
    """Keyword arguments of :class:`palooza.subdiv.Mesh` for a UsdGeomMesh ``prim`` at
    ``time``: its points, topology, creases, corners, holes and subdivision tags."""
    mesh, code = mesh_schema(prim), _code(time)
    return dict(
        points=_points(mesh, code),
        face_vertex_counts=_read(mesh.GetFaceVertexCountsAttr(), code, np.int64),
        face_vertex_indices=_read(mesh.GetFaceVertexIndicesAttr(), code, np.int64),
        crease_indices=_read(mesh.GetCreaseIndicesAttr(), code, np.int64),
        crease_lengths=_read(mesh.GetCreaseLengthsAttr(), code, np.int64),
        crease_sharpnesses=_read(mesh.GetCreaseSharpnessesAttr(), code, float),
        corner_indices=_read(mesh.GetCornerIndicesAttr(), code, np.int64),
        corner_sharpnesses=_read(mesh.GetCornerSharpnessesAttr(), code, float),
        hole_indices=_read(mesh.GetHoleIndicesAttr(), code, np.int64),
        interpolate_boundary=str(mesh.GetInterpolateBoundaryAttr().Get(code)),
        triangle_subdivision_rule=str(mesh.GetTriangleSubdivisionRuleAttr().Get(code)),
        subdivision_scheme=str(mesh.GetSubdivisionSchemeAttr().Get(code)),
        orientation=str(mesh.GetOrientationAttr().Get(code)),
    )


def subdiv_mesh(prim: Usd.Prim, time: float | Usd.TimeCode | None = None) -> Mesh:
    """The :class:`palooza.subdiv.Mesh` (limit surface) of a UsdGeomMesh ``prim`` at ``time``."""
    return Mesh(**mesh_arguments(prim, time))


@usd_reader
def is_deforming(prim: Usd.Prim) -> bool:
    """Whether the mesh's points or topology may change over time."""
    mesh = mesh_schema(prim)
    return any(attr.ValueMightBeTimeVarying() for attr in (
        mesh.GetPointsAttr(), mesh.GetFaceVertexCountsAttr(), mesh.GetFaceVertexIndicesAttr()))


@usd_reader
def point_samples(prim: Usd.Prim) -> tuple[list[float | None], list[NDArray[np.float64]]]:
    """``(times, points)``: the time codes of the mesh's points samples (``[None]``, the
    default time, when they are not animated) and the (n, 3) float64 points at each.
    Bad input when a sample is missing or the point count changes over time."""
    attr = mesh_schema(prim).GetPointsAttr()
    times = attr.GetTimeSamples() or [None]
    points = []
    for t in times:
        value = _read(attr, _code(t), np.float64)
        if not value.size:
            raise PaloozaError(f"{prim.GetPath()} has no points")
        points.append(limits.check_coordinates(value.reshape(-1, 3), prim.GetPath(),
                                               f"point at time {t}"))
    if any(len(p) != len(points[0]) for p in points):
        raise PaloozaError(f"{prim.GetPath()}: the point count changes over time")
    return times, points


_NUMBER_TYPES = {getattr(Sdf.ValueTypeNames, name).scalarType for name in (
    "Float", "Double", "Half", "Int", "UInt", "Int64", "UInt64", "UChar", "Bool",
    "Float2", "Float3", "Float4", "Double2", "Double3", "Double4", "Half2", "Half3", "Half4",
    "Int2", "Int3", "Int4")}


def _primvar_name(name: str) -> str:
    return name[len("primvars:"):] if name.startswith("primvars:") else name


def find_mesh(shot_stage: Usd.Stage, prim_path: str | Sdf.Path | None = None,
              primvar: str | None = None) -> Usd.Prim:
    """The UsdGeom.Mesh prim at ``prim_path``, else the stage's only mesh (carrying
    ``primvar`` when one is named)."""
    if prim_path is not None:
        return require_prim(shot_stage, prim_path, "Mesh", "a UsdGeom.Mesh")
    meshes = [p for p in shot_stage.Traverse() if p.IsA(UsdGeom.Mesh)]
    if primvar is not None:
        meshes = [p for p in meshes
                  if UsdGeom.PrimvarsAPI(p).HasPrimvar(_primvar_name(primvar))]
    if len(meshes) != 1:
        what = f" with primvar {primvar}" if primvar else ""
        raise PaloozaError(f"found {len(meshes)} meshes{what}: name one with --prim")
    return meshes[0]


@usd_reader
def vertex_weights(prim: Usd.Prim, primvar: str, n: int,
                   time: float | Usd.TimeCode | None = None) -> NDArray[np.float64]:
    """(n,) float64 per-vertex weights from the primvar ``primvar`` (``primvars:`` prefix
    optional) at ``time``; its first component where it has several."""
    found = UsdGeom.PrimvarsAPI(prim).GetPrimvar(_primvar_name(primvar))
    if not found:
        raise PaloozaError(f"{prim.GetPath()} has no primvar {primvar} and no such file exists")
    kind = found.GetTypeName().scalarType
    if kind not in _NUMBER_TYPES:
        raise PaloozaError(f"primvar {primvar} holds {kind}, not numbers: it must hold one "
                           "weight per point")
    values = found.ComputeFlattened(_code(time))
    if values is None or len(values) != n:
        raise PaloozaError(f"primvar {primvar} must hold one weight per point ({n} values, "
                           f"vertex interpolation; got {0 if values is None else len(values)})")
    weights = np.asarray(values, dtype=np.float64).reshape(n, -1)[:, 0]
    if not np.isfinite(weights).all():
        raise PaloozaError(f"primvar {primvar} holds a weight that is not finite")
    return weights


def author_points(shot_stage: Usd.Stage, prim_path: str | Sdf.Path,
                  times: Sequence[float | None], points: Sequence[ArrayLike]) -> None:
    """Author the mesh's points, one (n, 3) array per time code (None: the default
    time), into the stage's edit target, as float32 like UsdGeom's points; all finite
    or nothing at all."""
    prim = shot_stage.OverridePrim(prim_path)
    for t, X in zip(times, points, strict=True):
        limits.check_coordinates(X, prim_path, f"new point at time {t}")
    attr = UsdGeom.Mesh(prim).CreatePointsAttr()
    for t, X in zip(times, points, strict=True):
        value = Vt.Vec3fArray.FromNumpy(np.asarray(X, dtype=np.float32))
        attr.Set(value) if t is None else attr.Set(value, Usd.TimeCode(t))


def world_points(prim: Usd.Prim, frames: Times) -> tuple[NDArray[np.float64], bool]:
    """``(points, animated)``: (F, n, 3) world-space points of the mesh at ``frames``, where
    F is 1 unless its points or its transform are animated."""
    attr = mesh_schema(prim).GetPointsAttr()
    animated = attr.GetNumTimeSamples() > 1 or len(transform_times(prim)) > 1
    times = frames if animated else frames[:1]
    matrices = world_matrices(prim, times)
    points = [np.asarray(attr.Get(Usd.TimeCode(float(t))), dtype=float) @ m[:3, :3] + m[3, :3]
              for t, m in zip(times, matrices, strict=True)]
    return np.stack(points), animated
