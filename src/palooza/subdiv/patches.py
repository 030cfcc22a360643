"""The patch representation shared by CPU evaluation, queries and the GPU viewer.

The limit surface is covered by regular bicubic B-spline patches. Their control
vertices are linear combinations of the mesh points (a sparse stencil matrix built
once from topology), so an animated mesh only re-applies the stencils each frame; the
viewer keeps the control vertices in a float texture and each patch is 16 indices plus
its place in the ptex face.
"""

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from palooza.subdiv.refine import face_regular, grow, subdivide
from palooza.subdiv.rules import CORNER, SHARPNESS_INFINITE, vertex_rule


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
    """

    stencils: sp.csr_matrix
    cvs: np.ndarray
    face: np.ndarray
    origin: np.ndarray
    size: np.ndarray

    def __len__(self):
        return len(self.cvs)

    def control_vertices(self, points):
        """(n_cv, 3) control vertices for mesh ``points`` (n_points, 3)."""
        return self.stencils @ np.asarray(points, dtype=float)


def bspline_basis(t):
    """Uniform cubic B-spline weights and first derivatives at parameters ``t``.

    Returns ``(w, dw)``, each (len(t), 4): the weights of the four control vertices of
    a span at ``t`` in [0, 1] and their derivatives with respect to ``t``.
    """
    t = np.asarray(t, dtype=float)
    s = 1.0 - t
    w = np.stack((s**3, 3 * t**3 - 6 * t**2 + 4, -3 * t**3 + 3 * t**2 + 3 * t + 1, t**3), -1) / 6
    dw = np.stack((-(s**2), 3 * t**2 - 4 * t, -3 * t**2 + 2 * t + 1, t**2), -1) / 2
    return w, dw


def patch_weights(s, t):
    """(n, 16) weights of P, dP/ds and dP/dt at local (s, t), in the ``cvs`` order."""
    ws, dws = bspline_basis(s)
    wt, dwt = bspline_basis(t)

    def outer(a, b):
        return (b[:, :, None] * a[:, None, :]).reshape(len(a), 16)

    return outer(ws, wt), outer(dws, wt), outer(ws, dwt)


# Slots of the 4x4 grid (4 * j + i) seen from face corner k: the face vertex, the two
# points across edge k (near v_k, near v_k+1) and the diagonal point beyond v_k.
_FACE_SLOT = (5, 6, 10, 9)
_ACROSS_SLOTS = ((1, 2, 0), (7, 11, 3), (14, 13, 15), (8, 4, 12))
# Bezier slots of corner k: the corner, its edge points along the face's next and
# previous edges, and its interior point.
_BEZIER_SLOTS = ((0, 1, 4, 5), (3, 7, 2, 6), (15, 14, 11, 10), (12, 8, 13, 9))


def _point(vertex, width=8):
    """A control point as up to ``width`` (vertex, weight) terms: here one vertex."""
    idx = np.zeros((len(vertex), width), dtype=np.int64)
    w = np.zeros((len(vertex), width))
    idx[:, 0], w[:, 0] = vertex, 1.0
    return idx, w


def _combine(a, ca, b, cb):
    """``ca * a + cb * b`` for terms ``a`` and ``b``, kept at their width."""
    idx = np.concatenate([a[0], b[0]], 1)
    w = np.concatenate([a[1] * ca, b[1] * cb], 1)
    order = np.argsort(w == 0, axis=1, kind="stable")[:, : a[0].shape[1]]
    return np.take_along_axis(idx, order, 1), np.take_along_axis(w, order, 1)


def _where(mask, a, b):
    return np.where(mask[:, None], a[0], b[0]), np.where(mask[:, None], a[1], b[1])


def _terms_matrix(idx, w, n_vertices):
    """(rows, n_vertices) sparse matrix from per-row terms (rows, width)."""
    rows = np.repeat(np.arange(idx.shape[0]), idx.shape[1])
    keep = w.ravel() != 0
    return sp.csr_matrix((w.ravel()[keep], (rows[keep], idx.ravel()[keep])),
                         shape=(idx.shape[0], n_vertices))


def regular_patch_cvs(topo, wall, faces):
    """(16 P, V) sparse control vertices of the regular B-spline patches of ``faces``.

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
        a.append(_where(walls[k], _combine(v[k], 2.0, v[k - 1], -1.0), real_a))
        b.append(_where(walls[k], _combine(v[(k + 1) % 4], 2.0, v[(k + 2) % 4], -1.0), real_b))
        diag.append(_point(topo.vert[topo.prev[beyond]]))
    idx = np.zeros((len(faces), 16, 8), dtype=np.int64)
    w = np.zeros((len(faces), 16, 8))
    for k in range(4):
        prev = k - 1
        corner = _where(walls[k], _combine(b[prev], 2.0, a[prev], -1.0),
                        _where(walls[prev], _combine(a[k], 2.0, b[k], -1.0), diag[k]))
        slot_a, slot_b, slot_d = _ACROSS_SLOTS[k]
        for slot, p in ((_FACE_SLOT[k], v[k]), (slot_a, a[k]), (slot_b, b[k]), (slot_d, corner)):
            idx[:, slot], w[:, slot] = p
    return _terms_matrix(idx.reshape(-1, 8), w.reshape(-1, 8), topo.n_vertices)


def _tangent_scale(n):
    """Eigenvalue-based scale of the limit tangents at an interior vertex of valence n
    (OpenSubdiv ``CatmarkLimits::computeCoefficient``)."""
    cos_t = np.cos(2 * np.pi / n)
    return 16.0 / n / ((cos_t + 5.0) + np.sqrt((cos_t + 9.0) * (cos_t + 1.0)))


def _vertex_rings(topo, wall, h, walled):
    """Rings of the vertices at half-edges ``h`` (out of the corner, along the face);
    walls bound the ring where ``walled`` (C,) is true.

    Returns ``(ring, n_faces, boundary, face_in_ring)``: ring (C, 2 n + 2) holds the
    ring in OpenSubdiv's order ``e0, f0, e1, f1, ...`` (edge neighbours and quad
    diagonals, counter-clockwise; a boundary ring starts and ends at a wall and ends
    with its last edge neighbour), -1 past its end.
    """
    steps = int(topo.vertex_faces().max()) + 1
    g, back = h.copy(), np.zeros(len(h), dtype=np.int64)
    for _ in range(steps):
        go = ~(wall[g] & walled) & ((back == 0) | (g != h))
        g = np.where(go, topo.next[np.maximum(topo.twin[g], 0)], g)
        back += go
    boundary = wall[g] & walled
    start = np.where(boundary, g, h)
    face_in_ring = np.where(boundary, back, 0)
    ring = np.full((len(h), 2 * steps + 2), -1, dtype=np.int64)
    n_faces = np.zeros(len(h), dtype=np.int64)
    g, alive = start, np.ones(len(h), dtype=bool)
    for j in range(steps):
        ring[alive, 2 * j] = topo.dest(g[alive])
        ring[alive, 2 * j + 1] = topo.vert[topo.next[topo.next[g[alive]]]]
        n_faces += alive
        prev = topo.prev[g]
        closing = alive & wall[prev] & walled
        ring[closing, 2 * j + 2] = topo.vert[prev[closing]]
        g = np.where(alive & ~closing, topo.twin[prev], g)
        alive = alive & ~closing & (g != start)
    return ring, n_faces, boundary, face_in_ring


def _interior_corner_weights(n, width):
    """Ring weights (C, 3, width) of P, Ep, Em at interior corners of valence n:
    the limit position and OpenSubdiv's Gregory edge points along e0 and e1."""
    c = len(n)
    j = np.arange(width // 2)[None, :]
    nn = n[:, None].astype(float)
    inside = j < nn
    tan = (_tangent_scale(n) * 0.5 / (n + 5.0))[:, None]
    out = np.zeros((c, 3, width + 1))
    pos = np.zeros((c, width + 1))
    pos[:, 0] = n / (n + 5.0)
    pos[:, 1::2][:, : j.shape[1]] = np.where(inside, 4.0 / (nn * (nn + 5)), 0.0)
    pos[:, 2::2][:, : j.shape[1]] = np.where(inside, 1.0 / (nn * (nn + 5)), 0.0)
    for row, shift in ((1, 0), (2, 1)):
        cs = [tan * np.cos(2 * np.pi * (j + d - shift) / nn) for d in (-1, 0, 1)]
        t = np.zeros((c, width + 1))
        t[:, 1::2][:, : j.shape[1]] = np.where(inside, 2 * cs[0] + 4 * cs[1] + 2 * cs[2], 0.0)
        t[:, 2::2][:, : j.shape[1]] = np.where(inside, cs[1] + cs[2], 0.0)
        out[:, row] = pos + t
    out[:, 0] = pos
    return out


def _boundary_corner_weights(k, m, width):
    """Ring weights (C, 3, width) of P, Ep, Em at boundary corners with k faces, the
    patch being face m of the ring (OpenSubdiv ``ComputeBoundaryPointWeights``)."""
    c = len(k)
    kk = np.maximum(k, 1).astype(float)
    theta = np.pi / kk
    co, si = np.cos(theta), np.sin(theta)
    div = 1.0 / (3 * kk + co)
    last = 2 * k + 1  # slot of e_k, the last edge neighbour (slot 0 is the centre)
    rows = np.arange(c)
    pos = np.zeros((c, width + 1))
    pos[:, 0], pos[:, 1] = 4.0 / 6.0, 1.0 / 6.0
    pos[rows, last] += 1.0 / 6.0
    tan = np.zeros((c, width + 1))
    i = np.arange(1, width // 2)[None, :]
    inner = i < kk[:, None]
    sin_i, sin_i1 = np.sin(theta[:, None] * i), np.sin(theta[:, None] * (i + 1))
    tan[:, 1 + 2 * i[0]] = np.where(inner, 4 * sin_i * div[:, None] / 3, 0.0)
    tan[:, 2 + 2 * i[0]] = np.where(inner, (sin_i + sin_i1) * div[:, None] / 3, 0.0)
    alpha = -((1 + 2 * co) * np.sqrt(1 + co)) * div / np.sqrt(np.maximum(1 - co, 1e-300)) / 3
    tan[:, 0] = -4 * si * div / 3
    tan[:, 1] = alpha
    tan[:, 2] = si * div / 3
    tan[rows, last] = alpha
    out = np.zeros((c, 3, width + 1))
    out[:, 0] = pos
    for row, face, edge_slot, on_edge in ((1, m, 1, m == 0), (2, m + 1, last, m == k - 1)):
        ang = theta * face
        interior = pos + np.sin(ang)[:, None] * tan
        interior[:, 1] += np.cos(ang) / 6.0
        interior[rows, last] -= np.cos(ang) / 6.0
        edge = np.zeros((c, width + 1))
        edge[:, 0] = 2.0 / 3.0
        edge[rows, edge_slot] += 1.0 / 3.0
        out[:, row] = np.where(on_edge[:, None], edge, interior)
    return out


# Bezier -> B-spline change of basis of one cubic span (inverse of the B-spline's
# Bezier points (c0 + 4 c1 + c2) / 6, (4 c1 + 2 c2) / 6, (2 c1 + 4 c2) / 6, ...).
_BSPLINE_TO_BEZIER = np.array([[1, 4, 1, 0], [0, 4, 2, 0], [0, 2, 4, 0], [0, 1, 4, 1]]) / 6.0
_BEZIER_TO_BSPLINE = np.linalg.inv(_BSPLINE_TO_BEZIER)


def end_cap_cvs(topo, wall, sharp, faces):
    """(16 P, V) sparse B-spline control vertices of end-cap patches on ``faces``.

    The bicubic Bezier patch through OpenSubdiv's Gregory-basis corner points (limit
    position P and edge points Ep, Em of each corner: Loop et al. 2009 as OpenSubdiv
    3.5 computes them) with B-spline-style interior points, converted exactly to the
    B-spline basis. Positions and edge derivatives at the patch corners equal the
    Gregory end cap's; on a regular face it is the face's own B-spline patch.
    sharp: (V,) corner-rule vertices (P is the vertex, Ep/Em a third along the edges).
    """
    p_count = len(faces)
    h0 = topo.offsets[faces]
    # a dart (one inf-sharp edge) keeps its whole ring: its rule is smooth
    edge_wall = np.zeros(len(topo.edges), dtype=bool)
    edge_wall[topo.edge[wall]] = True
    darts = np.bincount(topo.edges.ravel(), np.repeat(edge_wall, 2), minlength=topo.n_vertices) == 1
    bez_rows, bez_cols, bez_w = [], [], []
    for k in range(4):
        h = h0 + k
        ring, n_faces, boundary, m = _vertex_rings(topo, wall, h, ~darts[topo.vert[h]])
        width = ring.shape[1]
        weights = np.where(
            boundary[:, None, None],
            _boundary_corner_weights(n_faces, m, width),
            _interior_corner_weights(np.maximum(n_faces, 1), width),
        )
        centre = topo.vert[h]
        verts = np.concatenate([centre[:, None], ring], 1)
        # OpenSubdiv also pins a boundary vertex with a single face (edgeOnly corners)
        is_sharp = sharp[centre] | (boundary & (n_faces == 1))
        corner_w = np.zeros_like(weights)
        corner_w[:, :, 0] = [1.0, 2.0 / 3.0, 2.0 / 3.0]
        sharp_verts = np.zeros_like(verts)
        sharp_verts[:, 0] = centre
        sharp_verts[:, 1] = topo.dest(h)
        sharp_verts[:, 2] = topo.vert[topo.prev[h]]
        corner_w[:, 1, 1] = corner_w[:, 2, 2] = 1.0 / 3.0
        weights = np.where(is_sharp[:, None, None], corner_w, weights)
        verts = np.where(is_sharp[:, None], sharp_verts, verts)
        slots = _BEZIER_SLOTS[k]
        for row in range(3):
            bez_rows.append(np.repeat(16 * np.arange(p_count) + slots[row], verts.shape[1]))
            bez_cols.append(verts.ravel())
            bez_w.append(weights[:, row].ravel())
        quad = [topo.vert[h0 + (k + d) % 4] for d in range(4)]
        for d, wd in zip((0, 1, 3, 2), (4 / 9, 2 / 9, 2 / 9, 1 / 9), strict=True):
            bez_rows.append(16 * np.arange(p_count) + slots[3])
            bez_cols.append(quad[d])
            bez_w.append(np.full(p_count, wd))
    w = np.concatenate(bez_w)
    cols = np.concatenate(bez_cols)
    keep = (w != 0) & (cols >= 0)
    bezier = sp.csr_matrix((w[keep], (np.concatenate(bez_rows)[keep], cols[keep])),
                           shape=(16 * p_count, topo.n_vertices))
    change = sp.kron(sp.identity(p_count), np.kron(_BEZIER_TO_BSPLINE, _BEZIER_TO_BSPLINE))
    return (change @ bezier).tocsr()


def _walls(level):
    t = level.topo
    return (t.twin < 0) | (level.edge_sharpness[t.edge] >= SHARPNESS_INFINITE)


def _sharp_corners(level):
    t = level.topo
    inf_v = level.vertex_sharpness >= SHARPNESS_INFINITE
    inf_e = np.bincount(t.edges.ravel(), np.repeat(level.edge_sharpness >= SHARPNESS_INFINITE, 2),
                        minlength=t.n_vertices)
    return vertex_rule(np.where(inf_v, level.vertex_sharpness, 0.0), inf_e) == CORNER


def _check_exact(level, cvs, what):
    used = np.unique(cvs.indices)
    if not level.valid[used].all():
        raise RuntimeError(f"internal error: {what} patch uses a point outside the refined region")


def build_patch_table(base, max_level, rings=2):
    """Feature-adaptive :class:`PatchTable` of a base :class:`~palooza.subdiv.refine.Level`.

    Regular faces become B-spline patches at the level where they appear; faces next
    to irregular features are refined (OpenSubdiv ``RefineAdaptive``) up to
    ``max_level``, where the remaining ones get :func:`end_cap_cvs` end caps. A deep
    ``max_level`` (10, as OpenSubdiv's reference) makes the end caps tiny enough for
    exact evaluation; 4 to 6 suits drawing. rings: vertex rings refined around each
    irregular face, enough for its children's patches.
    """
    level, parts = base, []
    for depth in range(max_level + 1):
        regular = face_regular(level)
        emit = np.flatnonzero(level.target & regular)
        need = level.target & ~regular
        last = depth == max_level or not need.any()
        faces = np.flatnonzero(need) if last else np.array([], dtype=np.int64)
        if last and np.any(level.topo.counts[faces] != 4):
            raise ValueError("non-quad faces need at least one level of refinement")
        for sel, make in ((emit, regular_patch_cvs), (faces, None)):
            if len(sel) == 0:
                continue
            if make is None:
                cvs = end_cap_cvs(level.topo, _walls(level), _sharp_corners(level), sel)
            else:
                cvs = make(level.topo, _walls(level), sel)
            _check_exact(level, cvs, "an end-cap" if make is None else "a regular")
            parts.append((cvs @ level.stencil, level.ptex[sel], level.origin[sel],
                          0.5 ** level.depth[sel]))
        if last:
            break
        level = subdivide(level, grow(level.topo, need, rings), need)
    return _assemble(parts, base.stencil.shape[1])


def _assemble(parts, n_points):
    """One :class:`PatchTable` from per-level parts, sharing control vertices that are
    plain base points (every regular patch of the base mesh reads the points directly)."""
    if not parts:
        empty = np.zeros(0)
        return PatchTable(sp.csr_matrix((0, n_points)), np.zeros((0, 16), np.int32),
                          empty.astype(np.int32), np.zeros((0, 2)), empty)
    rows = sp.vstack([p[0] for p in parts]).tocsr()
    rows.eliminate_zeros()
    nnz = np.diff(rows.indptr)
    plain = nnz == 1
    plain &= np.isclose(rows.data[np.minimum(rows.indptr[:-1], len(rows.data) - 1)], 1.0,
                        rtol=0, atol=1e-14)
    first_col = rows.indices[np.minimum(rows.indptr[:-1], len(rows.indices) - 1)]
    cv_id = np.empty(rows.shape[0], dtype=np.int64)
    cv_id[plain] = first_col[plain]
    other = np.flatnonzero(~plain)
    cv_id[other] = n_points + np.arange(len(other))
    stencils = sp.vstack([sp.identity(n_points, format="csr"), rows[other]]).tocsr()
    return PatchTable(
        stencils=stencils,
        cvs=cv_id.reshape(-1, 16).astype(np.int32),
        face=np.concatenate([p[1] for p in parts]).astype(np.int32),
        origin=np.concatenate([p[2] for p in parts]).astype(float),
        size=np.concatenate([p[3] for p in parts]).astype(float),
    )
