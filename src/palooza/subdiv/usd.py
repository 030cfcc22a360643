"""Reading a UsdGeomMesh prim's subdivision attributes for :class:`~palooza.subdiv.mesh.Mesh`.

Points are read at a time code; topology and tags use their authored (or fallback)
values, as UsdImaging hands them to OpenSubdiv.
"""

import numpy as np
from pxr import Usd, UsdGeom

from palooza.errors import PaloozaError


def mesh_arguments(prim, time=None):
    """Keyword arguments of ``Mesh(...)`` for a UsdGeomMesh ``prim`` at ``time``."""
    if not prim or not prim.IsA(UsdGeom.Mesh):
        raise PaloozaError(f"{prim.GetPath() if prim else prim}: not a UsdGeomMesh")
    mesh = UsdGeom.Mesh(prim)
    code = Usd.TimeCode.Default() if time is None else Usd.TimeCode(time)

    def read(attr, dtype):
        value = attr.Get(code)
        return np.zeros(0, dtype) if value is None else np.asarray(value, dtype=dtype)

    points = read(mesh.GetPointsAttr(), float)
    if points.size == 0:
        raise PaloozaError(f"{prim.GetPath()}: mesh has no points")
    return dict(
        points=points.reshape(-1, 3),
        face_vertex_counts=read(mesh.GetFaceVertexCountsAttr(), np.int64),
        face_vertex_indices=read(mesh.GetFaceVertexIndicesAttr(), np.int64),
        crease_indices=read(mesh.GetCreaseIndicesAttr(), np.int64),
        crease_lengths=read(mesh.GetCreaseLengthsAttr(), np.int64),
        crease_sharpnesses=read(mesh.GetCreaseSharpnessesAttr(), float),
        corner_indices=read(mesh.GetCornerIndicesAttr(), np.int64),
        corner_sharpnesses=read(mesh.GetCornerSharpnessesAttr(), float),
        hole_indices=read(mesh.GetHoleIndicesAttr(), np.int64),
        interpolate_boundary=str(mesh.GetInterpolateBoundaryAttr().Get(code)),
        triangle_subdivision_rule=str(mesh.GetTriangleSubdivisionRuleAttr().Get(code)),
        subdivision_scheme=str(mesh.GetSubdivisionSchemeAttr().Get(code)),
        orientation=str(mesh.GetOrientationAttr().Get(code)),
    )
