"""``Mesh``: a UsdGeomMesh as a Catmull-Clark limit surface (OpenSubdiv 3.5 semantics).

Plain constructor from USD's arrays (:func:`palooza.usd.mesh.subdiv_mesh` reads a
prim); evaluation at ptex locations, per-frame evaluators, watertight tessellation, and
the patch table the queries and the GPU viewer share.
"""

import functools

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, DTypeLike

from palooza.errors import PaloozaError
from palooza.polymesh import validate as validate_mesh
from palooza.subdiv.evaluate import Evaluator, evaluate_patches, locate
from palooza.subdiv.patches import PatchTable, build_patch_table
from palooza.subdiv.queries import Hit, LimitSurface
from palooza.subdiv.refine import base_level
from palooza.subdiv.rules import SHARPNESS_INFINITE
from palooza.subdiv.topology import build_topology, check_manifold_vertices

EXACT_LEVEL = 10  # isolation level of exact evaluation, as OpenSubdiv's reference
BOUNDARY_RULES = ("none", "edgeOnly", "edgeAndCorner")
TRIANGLE_RULES = ("catmullClark", "smooth")
SCHEMES = ("catmullClark", "bilinear", "none")
ORIENTATIONS = ("rightHanded", "leftHanded")


class Mesh:
    """A subdivision mesh with UsdGeomMesh's attributes and OpenSubdiv's semantics.

    points (n, 3); face_vertex_counts, face_vertex_indices: the polygons (any sizes
    >= 3, consistently oriented, manifold). crease_indices / crease_lengths /
    crease_sharpnesses: chains of vertices, one sharpness per chain or per edge
    (10 or more is infinitely sharp); corner_indices / corner_sharpnesses: vertex
    sharpness; hole_indices: faces without surface (they still shape their
    neighbours). interpolate_boundary: "edgeAndCorner" (USD's default: boundary
    curves are B-splines and corners stay put), "edgeOnly" (corners are smoothed),
    "none" (faces touching the boundary have no surface). triangle_subdivision_rule:
    "catmullClark" or "smooth" (OpenSubdiv's smooth-triangle edge weights).
    subdivision_scheme: "catmullClark", or "bilinear"/"none" for the polygons
    themselves; "loop" is not supported. orientation: "rightHanded" (USD's default:
    the front, where query normals point, is ``dP/du x dP/dv``) or "leftHanded".
    Locations are ptex faces (``Far::PtexIndices``: one per quad, one per corner of
    any other polygon) with OpenSubdiv's (u, v).
    """

    def __init__(self, points: ArrayLike, face_vertex_counts: ArrayLike,
                 face_vertex_indices: ArrayLike, *,
                 crease_indices: ArrayLike = (), crease_lengths: ArrayLike = (),
                 crease_sharpnesses: ArrayLike = (), corner_indices: ArrayLike = (),
                 corner_sharpnesses: ArrayLike = (), hole_indices: ArrayLike = (),
                 interpolate_boundary: str = "edgeAndCorner",
                 triangle_subdivision_rule: str = "catmullClark",
                 subdivision_scheme: str = "catmullClark",
                 orientation: str = "rightHanded") -> None:
        if subdivision_scheme == "loop":
            raise PaloozaError("subdivisionScheme loop is unsupported (catmullClark, "
                               "bilinear and none are)")
        _check_choice("subdivisionScheme", subdivision_scheme, SCHEMES)
        _check_choice("interpolateBoundary", interpolate_boundary, BOUNDARY_RULES)
        _check_choice("triangleSubdivisionRule", triangle_subdivision_rule, TRIANGLE_RULES)
        _check_choice("orientation", orientation, ORIENTATIONS)
        self.left_handed = orientation == "leftHanded"
        self.points, counts, indices = validate_mesh(points, face_vertex_counts,
                                                     face_vertex_indices)
        self.topology = build_topology(counts, indices, len(self.points))
        check_manifold_vertices(self.topology)
        self.scheme = subdivision_scheme
        self.interpolate_boundary = interpolate_boundary
        self.smooth_triangles = triangle_subdivision_rule == "smooth"
        self.edge_sharpness = _crease_sharpness(self.topology, crease_indices, crease_lengths,
                                                crease_sharpnesses)
        self.vertex_sharpness = _corner_sharpness(len(self.points), corner_indices,
                                                  corner_sharpnesses)
        self.hole = _holes(self.topology.n_faces, hole_indices)
        if interpolate_boundary == "none" and self.scheme == "catmullClark":
            self.hole |= _unsharpened_boundary_faces(self.topology, self.edge_sharpness)
        if interpolate_boundary == "edgeAndCorner":
            t = self.topology
            corner = (t.vertex_faces() == 1) & (t.vertex_edges() == 2)
            self.vertex_sharpness = np.where(corner, SHARPNESS_INFINITE, self.vertex_sharpness)
        counts = self.topology.counts
        self.ptex_count = np.where(counts == 4, 1, counts)
        self.ptex_start = np.concatenate(([0], np.cumsum(self.ptex_count)))[:-1]
        self._tables: dict[int, PatchTable] = {}

    @property
    def n_ptex_faces(self) -> int:
        return int(self.ptex_count.sum())

    @property
    def ptex_hole(self) -> np.ndarray:
        """(n_ptex,) ptex faces without limit surface (holes, and with
        interpolateBoundary none the faces at the boundary)."""
        return np.repeat(self.hole, self.ptex_count)

    def patch_table(self, level: int = EXACT_LEVEL) -> PatchTable:
        """The :class:`PatchTable` isolated to ``level`` (cached): 10 for exact
        evaluation, 4 to 6 for drawing (B-spline end caps approximate there)."""
        if level not in self._tables:
            if self.scheme == "catmullClark":
                base = base_level(self.topology, len(self.points), self.edge_sharpness,
                                  self.vertex_sharpness, self.hole, self.ptex_start,
                                  self.smooth_triangles)
                self._tables[level] = build_patch_table(base, max(int(level), 1))
            else:
                self._tables[level] = bilinear_patch_table(self)
        return self._tables[level]

    def evaluate(self, face: ArrayLike, u: ArrayLike, v: ArrayLike,
                 points: ArrayLike | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Limit position and ptex derivatives ``(P, dPdu, dPdv)``, each (N, 3), at
        ptex ``face`` (N,) and ``u``, ``v`` (N,) in [0, 1]; ``points`` replaces the
        mesh's points (same count)."""
        table = self.patch_table()
        patch, s, t = locate(table, face, u, v)
        cv = table.control_vertices(self._points(points))
        return evaluate_patches(table, cv, patch, s, t)

    def evaluator(self, face: ArrayLike, u: ArrayLike, v: ArrayLike, level: int = EXACT_LEVEL,
                  dtype: DTypeLike = np.float64, threads: int = 1) -> Evaluator:
        """An :class:`Evaluator` for these locations: ``ev(points)`` -> (P, dPdu, dPdv)."""
        return Evaluator(self.patch_table(level), face, u, v, dtype=dtype, threads=threads)

    def tessellate(self, level: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                              np.ndarray]:
        """Watertight triangle mesh of the limit surface: every ptex face cut into a
        ``2**level`` grid, samples on shared edges and corners computed once.

        Returns ``(vertices (n, 3), triangles (m, 3), face, u, v)``, the last three
        giving each vertex's ptex location.
        """
        from palooza.subdiv.tessellate import ptex_grid

        face, u, v, triangles = ptex_grid(self, int(level))
        return self.evaluate(face, u, v)[0], triangles, face, u, v

    def closest_point(self, points: ArrayLike) -> Hit:
        """Closest limit-surface points to ``points`` (n, 3): a
        :class:`~palooza.subdiv.queries.Hit` (see :mod:`palooza.subdiv.queries`)."""
        return self.limit_surface.closest_point(points)

    def raycast(self, origins: ArrayLike, directions: ArrayLike) -> Hit:
        """First limit-surface hits of rays (n, 3) each: a
        :class:`~palooza.subdiv.queries.Hit` (see :mod:`palooza.subdiv.queries`)."""
        return self.limit_surface.raycast(origins, directions)

    @functools.cached_property
    def limit_surface(self) -> LimitSurface:
        """The query structure over the exact patch table and the mesh's points, its
        normals facing the mesh's front."""
        table = self.patch_table()
        return LimitSurface(table, table.control_vertices(self.points), flip=self.left_handed)

    def _points(self, points):
        if points is None:
            return self.points
        points = np.asarray(points, dtype=float)
        if points.shape != self.points.shape:
            raise PaloozaError(f"points must have shape {self.points.shape}, got {points.shape}")
        if not np.isfinite(points).all():
            raise PaloozaError("points contain NaN or infinite values")
        return points


def _check_choice(name, value, allowed):
    if value not in allowed:
        raise PaloozaError(f"{name} {value!r} is not one of {', '.join(allowed)}")


def _crease_sharpness(topo, indices, lengths, sharpnesses):
    """(E,) edge sharpness from USD's crease chains."""
    indices = np.asarray(indices, dtype=np.int64).ravel()
    lengths = np.asarray(lengths, dtype=np.int64).ravel()
    sharp = np.asarray(sharpnesses, dtype=float).ravel()
    out = np.zeros(len(topo.edges))
    if len(indices) == 0 and len(lengths) == 0 and len(sharp) == 0:
        return out
    if np.any(lengths < 2) or lengths.sum() != len(indices):
        raise PaloozaError(
            f"creaseLengths (sum {lengths.sum()}, each >= 2) do not match the "
            f"{len(indices)} creaseIndices"
        )
    n_edges = int((lengths - 1).sum())
    if len(sharp) == len(lengths):
        per_edge = np.repeat(sharp, lengths - 1)
    elif len(sharp) == n_edges:
        per_edge = sharp
    else:
        raise PaloozaError(
            f"creaseSharpnesses has {len(sharp)} values: need one per crease "
            f"({len(lengths)}) or one per crease edge ({n_edges})"
        )
    if np.any(~np.isfinite(per_edge)) or np.any(per_edge < 0):
        raise PaloozaError("creaseSharpnesses must be finite and non-negative")
    starts = np.concatenate(([0], np.cumsum(lengths)))[:-1]
    last = np.zeros(len(indices), dtype=bool)
    last[starts + lengths - 1] = True
    a, b = indices[:-1][~last[:-1]], indices[1:][~last[:-1]]
    n = topo.n_vertices
    if np.any((indices < 0) | (indices >= n)):
        raise PaloozaError(f"creaseIndices refer to vertices outside 0..{n - 1}")
    keys = topo.edges[:, 0] * n + topo.edges[:, 1]
    want = np.minimum(a, b) * n + np.maximum(a, b)
    pos = np.minimum(np.searchsorted(keys, want), len(keys) - 1)
    missing = keys[pos] != want
    if np.any(missing):
        i = int(np.flatnonzero(missing)[0])
        raise PaloozaError(f"crease edge ({a[i]}, {b[i]}) is not an edge of the mesh")
    np.maximum.at(out, pos, per_edge)
    return out


def _corner_sharpness(n_points, indices, sharpnesses):
    """(V,) vertex sharpness from USD's corners."""
    indices = np.asarray(indices, dtype=np.int64).ravel()
    sharp = np.asarray(sharpnesses, dtype=float).ravel()
    if len(indices) != len(sharp):
        raise PaloozaError(
            f"cornerIndices ({len(indices)}) and cornerSharpnesses ({len(sharp)}) differ in length"
        )
    if np.any((indices < 0) | (indices >= n_points)):
        raise PaloozaError(f"cornerIndices refer to vertices outside 0..{n_points - 1}")
    if np.any(~np.isfinite(sharp)) or np.any(sharp < 0):
        raise PaloozaError("cornerSharpnesses must be finite and non-negative")
    out = np.zeros(n_points)
    np.maximum.at(out, indices, sharp)
    return out


def _holes(n_faces, indices):
    indices = np.asarray(indices, dtype=np.int64).ravel()
    if np.any((indices < 0) | (indices >= n_faces)):
        raise PaloozaError(f"holeIndices refer to faces outside 0..{n_faces - 1}")
    hole = np.zeros(n_faces, dtype=bool)
    hole[indices] = True
    return hole


def _unsharpened_boundary_faces(topo, edge_sharpness):
    """Faces OpenSubdiv drops for interpolateBoundary none: those at a boundary
    vertex with a boundary edge not made infinitely sharp by a crease."""
    soft = (topo.edge_faces == 1) & (edge_sharpness < SHARPNESS_INFINITE)
    vert = np.zeros(topo.n_vertices, dtype=bool)
    vert[topo.edges[soft].ravel()] = True
    return np.bincount(topo.face, vert[topo.vert], minlength=topo.n_faces) > 0


def bilinear_patch_table(mesh: Mesh) -> PatchTable:
    """Patches of the polygons themselves (schemes bilinear/none): each ptex quad
    (a quad, or a corner's quad of centroid and edge midpoints) is bilinear, which
    a bicubic B-spline patch holds exactly with linearly extrapolated control points."""
    from palooza.subdiv.tessellate import ptex_quads

    quads, stencil, face = ptex_quads(mesh)
    keep = ~mesh.ptex_hole[face]
    quads, face = quads[keep], face[keep]
    ext = np.array([[2.0, -1.0], [1.0, 0.0], [0.0, 1.0], [-1.0, 2.0]])  # along one axis
    rows, cols, vals = [], [], []
    corner_of = np.array([[0, 3], [1, 2]])  # corner index at (a, b) in {0, 1}^2
    for j in range(4):
        for i in range(4):
            for a in range(2):
                for b in range(2):
                    w = ext[i, a] * ext[j, b]
                    if w:
                        rows.append(16 * np.arange(len(quads)) + 4 * j + i)
                        cols.append(quads[:, corner_of[a, b]])
                        vals.append(np.full(len(quads), w))
    cv = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                       shape=(16 * len(quads), stencil.shape[0]))
    return PatchTable(
        stencils=(cv @ stencil).tocsr(),
        cvs=np.arange(16 * len(quads), dtype=np.int32).reshape(-1, 16),
        face=face.astype(np.int32),
        origin=np.zeros((len(quads), 2)),
        size=np.ones(len(quads)),
    )
