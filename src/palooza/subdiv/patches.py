"""The patch representation shared by CPU evaluation, queries and the GPU viewer.

The limit surface is covered by regular bicubic B-spline patches. Their control
vertices are linear combinations of the mesh points (a sparse stencil matrix built
once from topology), so an animated mesh only re-applies the stencils each frame; the
viewer keeps the control vertices in a float texture and each patch is 16 indices plus
its place in the ptex face. End caps (endcaps.py) also carry their Gregory points for
exact CPU evaluation.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

from palooza.subdiv.endcaps import end_cap_patches
from palooza.subdiv.refine import (
    Level,
    face_regular,
    grow,
    refinement,
    same_structure,
    subdivide,
)
from palooza.subdiv.rules import CORNER, SHARPNESS_INFINITE, vertex_rule
from palooza.subdiv.topology import Topology


@dataclass(frozen=True)
class PatchTable:
    """Bicubic B-spline patches covering the limit surface (or an approximation of it).

    stencils: (n_cv, n_points) sparse matrix; control vertices = ``stencils @ points``.
    cvs: (n_patches, 16) int32 indices into the control vertices, row-major over the
        4x4 grid: ``cvs[p, 4 * j + i]`` is control vertex i along u and j along v.
    face: (n_patches,) int32 ptex face (OpenSubdiv ``Far::PtexIndices`` numbering).
    origin: (n_patches, 2) float64 ptex (u, v) of the patch's (s, t) = (0, 0) corner.
    size: (n_patches,) float64 side of the patch in ptex (u, v): ``2 ** -depth``.
    A ptex location (u, v) in patch p has local ``(s, t) = ((u, v) - origin[p]) / size[p]``
    and ``dP/du = dP/ds / size[p]``.
    gregory: optional (n_patches, 20) int32 control vertices of the Gregory patch an
        end-cap patch stands for (-1 rows elsewhere): exact CPU evaluation uses it
        (:func:`~palooza.subdiv.basis.gregory_weights`), the viewer draws the B-spline
        ``cvs``.
    """

    stencils: sp.csr_matrix
    cvs: np.ndarray
    face: np.ndarray
    origin: np.ndarray
    size: np.ndarray
    gregory: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.cvs)

    def control_vertices(self, points: ArrayLike) -> np.ndarray:
        """(n_cv, 3) control vertices for mesh ``points`` (n_points, 3)."""
        return self.stencils @ np.asarray(points, dtype=float)


# Slots of the 4x4 grid (4 * j + i) seen from face corner k: the face vertex, the two
# points across edge k (near v_k, near v_k+1) and the diagonal point beyond v_k.
_FACE_SLOT = (5, 6, 10, 9)
_ACROSS_SLOTS = ((1, 2, 0), (7, 11, 3), (14, 13, 15), (8, 4, 12))


def _point(vertex):
    """A control point as two (vertex, weight) terms: here one vertex."""
    return np.stack([vertex, vertex], 1), np.stack([np.ones(len(vertex)), np.zeros(len(vertex))], 1)


def _mirror(a, b):
    """``2 a - b`` of one-vertex points (a phantom control point), as two terms."""
    return np.stack([a[0][:, 0], b[0][:, 0]], 1), np.tile([2.0, -1.0], (len(a[0]), 1))


def _where(mask, a, b):
    return np.where(mask[:, None], a[0], b[0]), np.where(mask[:, None], a[1], b[1])


def _terms_matrix(idx, w, n_vertices):
    """(rows, n_vertices) sparse matrix from per-row terms (rows, width)."""
    rows = np.repeat(np.arange(idx.shape[0]), idx.shape[1])
    keep = w.ravel() != 0
    return sp.csr_matrix((w.ravel()[keep], (rows[keep], idx.ravel()[keep])),
                         shape=(idx.shape[0], n_vertices))


def regular_patch_cvs(topo: Topology, wall: NDArray[np.bool_], faces: NDArray[np.intp]
                      ) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """Control vertices of the regular B-spline patches of ``faces`` as terms: ``(idx,
    w)``, each (16 P, 4), control vertex r = sum of ``w[r, j]`` times vertex ``idx[r, j]``.

    topo: quad-mesh :class:`~palooza.subdiv.topology.Topology` whose faces start at
    their ptex (u, v) corner; wall: (H,) half-edges on a boundary or an inf-sharp
    crease, where the missing row of control vertices is the mirror ``2 p1 - p2``
    (OpenSubdiv's boundary patches, which interpolate the boundary curve).
    """
    h0 = topo.offsets[faces]
    hk = [h0 + k for k in range(4)]
    v = [_point(topo.vert[h]) for h in hk]
    walls = [wall[h] for h in hk]
    a, b, diag = [], [], []
    for k in range(4):
        t = np.maximum(topo.twin[hk[k]], 0)
        across = topo.next[t]
        beyond = np.maximum(topo.twin[across], 0)
        real_a, real_b = _point(topo.vert[topo.next[across]]), _point(topo.vert[topo.prev[t]])
        a.append(_where(walls[k], _mirror(v[k], v[k - 1]), real_a))
        b.append(_where(walls[k], _mirror(v[(k + 1) % 4], v[(k + 2) % 4]), real_b))
        diag.append(_point(topo.vert[topo.prev[beyond]]))
    # slot-major while filling (each slot's rows contiguous), face-major when returned
    idx = np.zeros((16, len(faces), 4), dtype=np.int64)
    w = np.zeros((16, len(faces), 4))
    for k in range(4):
        prev = k - 1
        # 2 p - q of two-term points p, q: four terms
        across_k = (np.concatenate([b[prev][0], a[prev][0]], 1),
                    np.concatenate([2 * b[prev][1], -a[prev][1]], 1))
        along_k = (np.concatenate([a[k][0], b[k][0]], 1),
                   np.concatenate([2 * a[k][1], -b[k][1]], 1))
        real = (np.pad(diag[k][0], ((0, 0), (0, 2))), np.pad(diag[k][1], ((0, 0), (0, 2))))
        corner = _where(walls[k], across_k, _where(walls[prev], along_k, real))
        slot_a, slot_b, slot_d = _ACROSS_SLOTS[k]
        for slot, p in ((_FACE_SLOT[k], v[k]), (slot_a, a[k]), (slot_b, b[k])):
            idx[slot, :, :2], w[slot, :, :2] = p
        idx[slot_d], w[slot_d] = corner
    return idx.transpose(1, 0, 2).reshape(-1, 4), w.transpose(1, 0, 2).reshape(-1, 4)


def _walls(level):
    t = level.topo
    return (t.twin < 0) | (level.edge_sharpness[t.edge] >= SHARPNESS_INFINITE)


def _sharp_corners(level):
    t = level.topo
    inf_v = level.vertex_sharpness >= SHARPNESS_INFINITE
    inf_e = np.bincount(t.edges.ravel(), np.repeat(level.edge_sharpness >= SHARPNESS_INFINITE, 2),
                        minlength=t.n_vertices)
    return vertex_rule(np.where(inf_v, level.vertex_sharpness, 0.0), inf_e) == CORNER


def _check_exact(level, used, what):
    """Raise if any of the level's points ``used`` (indices) is not exact."""
    if not level.valid[used].all():
        raise RuntimeError(f"internal error: {what} patch uses a point outside the refined region")


def build_patch_table(base: Level, max_level: int, rings: int = 1) -> PatchTable:
    """Feature-adaptive :class:`PatchTable` of a base :class:`~palooza.subdiv.refine.Level`.

    Regular faces become B-spline patches at the level where they appear; faces next
    to irregular features are refined (OpenSubdiv ``RefineAdaptive``) up to
    ``max_level``, where the remaining ones get :func:`end_cap_patches` end caps. A deep
    ``max_level`` (10, as OpenSubdiv's reference) makes the end caps tiny enough for
    exact evaluation; 4 to 6 suits drawing. rings: vertex rings refined around each
    irregular face; one is enough: every control vertex of its children's patches is
    a vertex, edge or face point of its corners' 1-rings.
    """
    level, parts = base, []
    previous = regular_cvs = plan = None
    for depth in range(max_level + 1):
        repeat = previous is not None and same_structure(previous, level)
        if not repeat:
            regular = face_regular(level)
            emit = np.flatnonzero(level.target & regular)
            need = level.target & ~regular
            regular_cvs = None
            plan = None
        last = depth == max_level or not need.any()
        faces = np.flatnonzero(need) if last else np.array([], dtype=np.int64)
        if last and np.any(level.topo.counts[faces] != 4):
            raise ValueError("non-quad faces need at least one level of refinement")
        walls = _walls(level)
        if len(emit):
            if regular_cvs is None:
                regular_cvs = _shared_points(*regular_patch_cvs(level.topo, walls, emit),
                                             level.topo.n_vertices)
                _check_exact(level, np.r_[regular_cvs[0], regular_cvs[2].indices], "a regular")
            vertices, ids, mixed = regular_cvs
            rows = sp.vstack([level.stencil[vertices], mixed @ level.stencil]).tocsr()
            parts.append(PatchPart(rows, ids, None, level.ptex[emit], level.origin[emit],
                                   0.5 ** level.depth[emit]))
        if len(faces):
            gregory, cvs = end_cap_patches(level.topo, walls, _sharp_corners(level), faces)
            _check_exact(level, gregory.indices, "an end-cap")
            parts.append(PatchPart(cvs @ level.stencil, np.arange(cvs.shape[0]),
                                   gregory @ level.stencil, level.ptex[faces],
                                   level.origin[faces], 0.5 ** level.depth[faces]))
        if last:
            break
        if plan is None:
            plan = refinement(level, grow(level.topo, need, rings), need)
        previous, level = level, subdivide(level, None, None, plan)
    return _assemble(parts, base.stencil.shape[1])


def _plain(rows):
    """Rows of a CSR matrix that are one column with weight 1, and that column."""
    nnz = np.diff(rows.indptr)
    first = np.minimum(rows.indptr[:-1], max(len(rows.data) - 1, 0))
    plain = (nnz == 1) & np.isclose(rows.data[first], 1.0, rtol=0, atol=1e-14)
    return plain, rows.indices[first]


def _shared_points(idx, w, n_vertices):
    """Split control vertices given as terms (see :func:`regular_patch_cvs`) into level
    points used as they are, each kept once, and mixed rows (phantoms): ``(vertices,
    ids, mixed)``, ``ids`` numbering the rows of ``[vertices; mixed]`` for each control
    vertex, ``mixed`` a sparse matrix over the level's points."""
    single = (w[:, 0] == 1.0) & ~np.any(w[:, 1:], axis=1)
    rest = np.flatnonzero(~single)
    mixed = _terms_matrix(idx[rest], w[rest], n_vertices)
    mixed.eliminate_zeros()
    # terms of one vertex that sum to weight 1 are that vertex too
    plain_rest, column_rest = _plain(mixed)
    plain = single.copy()
    plain[rest[plain_rest]] = True
    column = idx[:, 0].copy()
    column[rest[plain_rest]] = column_rest[plain_rest]
    vertices, ids = np.unique(column[plain], return_inverse=True)
    out = np.empty(len(idx), dtype=np.int64)
    out[plain] = ids.ravel()
    still = ~plain
    out[still] = len(vertices) + np.arange(int(still.sum()))
    return vertices, out, mixed[np.flatnonzero(~plain_rest)]


class PatchPart(NamedTuple):
    """The patches one refinement level adds to the table: ``rows`` (sparse, over the
    base points) the stencils of their distinct control vertices, ``ids`` (16 per patch)
    each control vertex's row, ``gregory`` the 20 Gregory points per patch as stencils
    (end caps) or None (regular B-spline patches), ``face`` the ptex face, ``origin``
    (k, 2) and ``size`` (k,) the patch's (u, v) square in it."""

    rows: sp.csr_matrix
    ids: np.ndarray
    gregory: sp.csr_matrix | None
    face: np.ndarray
    origin: np.ndarray
    size: np.ndarray


def _assemble(parts, n_points):
    """One :class:`PatchTable` from the levels' :class:`PatchPart` s: control vertices
    that are plain base points are the points themselves (every regular patch of the
    base mesh reads them directly)."""
    if not parts:
        empty = np.zeros(0)
        return PatchTable(sp.csr_matrix((0, n_points)), np.zeros((0, 16), np.int32),
                          empty.astype(np.int32), np.zeros((0, 2)), empty)
    rows = sp.vstack([p.rows for p in parts]).tocsr()
    rows.eliminate_zeros()
    offsets = np.cumsum([0] + [p.rows.shape[0] for p in parts])
    plain, column = _plain(rows)
    row_id = np.where(plain, column, n_points + np.cumsum(~plain) - 1)
    other = np.flatnonzero(~plain)
    cv_id = np.concatenate([row_id[off + p.ids] for off, p in zip(offsets, parts, strict=False)])
    blocks = [sp.identity(n_points, format="csr"), rows[other]]
    n_patches = [len(p.ids) // 16 for p in parts]
    gregory = np.full((sum(n_patches), 20), -1, dtype=np.int64)
    start, next_cv = 0, n_points + len(other)
    for part, count in zip(parts, n_patches, strict=True):
        if part.gregory is not None:
            gregory[start:start + count] = next_cv + np.arange(20 * count).reshape(-1, 20)
            blocks.append(part.gregory.tocsr())
            next_cv += 20 * count
        start += count
    return PatchTable(
        stencils=sp.vstack(blocks).tocsr(),
        cvs=cv_id.reshape(-1, 16).astype(np.int32),
        face=np.concatenate([p.face for p in parts]).astype(np.int32),
        origin=np.concatenate([p.origin for p in parts]).astype(float),
        size=np.concatenate([p.size for p in parts]).astype(float),
        gregory=gregory.astype(np.int32) if (gregory >= 0).any() else None,
    )
