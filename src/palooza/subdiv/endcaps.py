"""Gregory end caps: the patches OpenSubdiv puts where refinement stops near a feature.

Corner points P, Ep, Em and face points Fp, Fm as OpenSubdiv 3.5's ``GregoryConverter``
computes them, and the exact conversion of the matching bicubic Bezier patch to the
B-spline basis the viewer draws; the Gregory weights themselves are in basis.py.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from palooza.subdiv.basis import BEZIER_TO_BSPLINE, GREGORY_BEZIER_SLOTS
from palooza.subdiv.topology import Topology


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


def _ring_matrix(verts, weights):
    """(C, V) sparse rows from ring vertices (C, W) and their weights (C, W)."""
    rows = np.repeat(np.arange(verts.shape[0]), verts.shape[1])
    keep = (weights.ravel() != 0) & (verts.ravel() >= 0)
    return sp.csr_matrix((weights.ravel()[keep], (rows[keep], verts.ravel()[keep])),
                         shape=(verts.shape[0], int(verts.max()) + 1))


def _corner_frames(topo, wall, sharp, h0):
    """Per face corner: the P, Ep, Em rows (each (P, V) sparse) and the topology the
    face points need (OpenSubdiv ``GregoryConverter`` corner classification)."""
    n_v = topo.n_vertices
    edge_wall = np.zeros(len(topo.edges), dtype=bool)
    edge_wall[topo.edge[wall]] = True
    # a dart (one inf-sharp edge) keeps its whole ring: its rule is smooth
    darts = np.bincount(topo.edges.ravel(), np.repeat(edge_wall, 2), minlength=n_v) == 1
    corners = []
    for k in range(4):
        h = h0 + k
        centre = topo.vert[h]
        ring, n_faces, boundary, m = _vertex_rings(topo, wall, h, ~darts[centre])
        width = ring.shape[1]
        weights = np.where(
            boundary[:, None, None],
            _boundary_corner_weights(n_faces, m, width),
            _interior_corner_weights(np.maximum(n_faces, 1), width),
        )
        verts = np.concatenate([centre[:, None], ring], 1)
        # OpenSubdiv also pins a boundary vertex with a single face (edgeOnly corners)
        is_sharp = sharp[centre] | (boundary & (n_faces == 1))
        pinned = np.zeros_like(weights)
        pinned[:, :, 0] = [1.0, 2.0 / 3.0, 2.0 / 3.0]
        pinned_verts = np.full_like(verts, -1)
        pinned_verts[:, 0] = centre
        pinned_verts[:, 1] = topo.dest(h)
        pinned_verts[:, 2] = topo.vert[topo.prev[h]]
        pinned[:, 1, 1] = pinned[:, 2, 2] = 1.0 / 3.0
        weights = np.where(is_sharp[:, None, None], pinned, weights)
        pts = np.where(is_sharp[:, None], pinned_verts, verts)
        rows = [_ring_matrix(pts, weights[:, r]) for r in range(3)]
        regular = ((n_faces << boundary) == 4) & ~is_sharp
        angle = np.where(regular, np.pi / 2,
                         np.where(boundary, np.pi, 2 * np.pi) / np.maximum(n_faces, 1))
        corners.append(dict(rows=rows, ring=verts, n_faces=n_faces, boundary=boundary, m=m,
                            regular=regular, cos=np.cos(angle), sharp=is_sharp))
    return corners


def _face_point(corners, k, far, far_row, sign, n_v):
    """OpenSubdiv's Gregory face point of corner k next to the edge toward corner
    ``far``: ``cos_far / 3 P + (3 - 2 cos_near - cos_far) / 3 E_near
    + 2 cos_near / 3 E_far`` plus the ring term across the interior edge."""
    c, f = corners[k], corners[far]
    ring = c["ring"]
    valence = c["n_faces"] + c["boundary"]
    i = (c["m"] + (0 if sign > 0 else 1)) % valence
    prev, nxt = (i + valence - 1) % valence, (i + 1) % valence
    r = np.zeros(ring.shape, dtype=float)
    rows = np.arange(len(r))
    width = ring.shape[1]
    for slot, w in ((1 + 2 * prev, -sign / 9), (2 + 2 * prev, -sign / 18),
                    (2 + 2 * i, sign / 18), (1 + 2 * nxt, sign / 9)):
        np.add.at(r, (rows, np.minimum(slot, width - 1)), np.where(slot < width, w, 0.0))
    e_near = c["rows"][1] if sign > 0 else c["rows"][2]
    shape = (len(r), n_v)
    out = (_pad(c["rows"][0], shape, f["cos"] / 3)
           + _pad(e_near, shape, (3 - 2 * c["cos"] - f["cos"]) / 3)
           + _pad(f["rows"][far_row], shape, 2 * c["cos"] / 3))
    return out + _pad(_ring_matrix(ring, r), shape)


def _pad(m, shape, scale=None):
    """``m`` (sparse) widened to ``shape``, its rows optionally times ``scale``."""
    m = m.tocsr()
    data = m.data if scale is None else m.data * np.repeat(scale, np.diff(m.indptr))
    return sp.csr_matrix((data, m.indices, m.indptr), shape=shape)


def end_cap_patches(topo: Topology, wall: NDArray[np.bool_], sharp: NDArray[np.bool_],
                    faces: NDArray[np.intp]) -> tuple[Any, Any]:
    """Gregory end caps on ``faces``: ``(gregory (20 P, V), bspline (16 P, V))`` sparse.

    gregory: per corner P, Ep, Em, Fp, Fm as OpenSubdiv 3.5's ``GregoryConverter``
    computes them (limit position and tangents from eigen-analysis, face points after
    Loop et al. 2009), evaluated with :func:`~palooza.subdiv.basis.gregory_weights`.
    bspline: the bicubic Bezier patch with the same corners and edge points and face
    points averaged, converted exactly to the B-spline basis (the single patch type of
    the viewer).
    sharp: (V,) corner-rule vertices (P is the vertex, Ep/Em a third along the edges).
    """
    n_v = topo.n_vertices
    p_count = len(faces)
    h0 = topo.offsets[faces]
    corners = _corner_frames(topo, wall, sharp, h0)
    shape = (p_count, n_v)
    quad = [topo.vert[h0 + d] for d in range(4)]
    points: list[Any] = [None] * 20  # sparse rows, one per Gregory control point
    for k in range(4):
        c = corners[k]
        nxt, prv = (k + 1) % 4, (k + 3) % 4
        reg_face = _ring_matrix(np.stack([quad[k], quad[prv], quad[nxt], quad[(k + 2) % 4]], 1),
                                np.tile([4 / 9, 2 / 9, 2 / 9, 1 / 9], (p_count, 1)))
        reg_face = _pad(reg_face, shape)
        fp_reg = c["regular"] & corners[nxt]["regular"]
        fm_reg = c["regular"] & corners[prv]["regular"]
        fp_copy = np.zeros(p_count, dtype=bool)
        fm_copy = np.zeros(p_count, dtype=bool)
        multi = c["boundary"] & (c["n_faces"] > 1)
        ep_on = multi & (c["m"] == 0)
        em_on = multi & (c["m"] == c["n_faces"] - 1)
        fp_reg = np.where(ep_on, fm_reg, fp_reg)
        fp_copy = ep_on & ~fp_reg
        fm_reg = np.where(em_on, fp_reg, fm_reg)
        fm_copy = em_on & ~fm_reg
        single = c["boundary"] & (c["n_faces"] == 1)
        fp_reg, fm_reg = fp_reg | single, fm_reg | single
        fp = _face_point(corners, k, nxt, 2, 1.0, n_v)
        fm = _face_point(corners, k, prv, 1, -1.0, n_v)
        fp_final = _select(fp_reg, reg_face, _select(fp_copy, fm, fp))
        fm_final = _select(fm_reg, reg_face, _select(fm_copy, fp, fm))
        for r, row in enumerate([_pad(c["rows"][0], shape), _pad(c["rows"][1], shape),
                                 _pad(c["rows"][2], shape), fp_final, fm_final]):
            points[5 * k + r] = row
    gregory = _interleave(points, p_count)
    bezier: list[Any] = [None] * 16
    for k in range(4):
        slots = GREGORY_BEZIER_SLOTS[k]
        bezier[slots[0]], bezier[slots[1]], bezier[slots[2]] = points[5 * k: 5 * k + 3]
        bezier[slots[3]] = 0.5 * (points[5 * k + 3] + points[5 * k + 4])
    change = sp.kron(sp.identity(p_count), np.kron(BEZIER_TO_BSPLINE, BEZIER_TO_BSPLINE))
    return gregory, (change @ _interleave(bezier, p_count)).tocsr()


def _select(mask, a, b):
    """Rows of ``a`` where ``mask``, else of ``b`` (sparse, same shape)."""
    rows = np.arange(len(mask))
    return sp.vstack([a, b]).tocsr()[np.where(mask, rows, rows + len(mask))]


def _interleave(rows, p_count):
    """Stack per-slot (P, V) matrices as (len(rows) P, V), patch-major."""
    stacked = sp.vstack(rows).tocsr()
    n = len(rows)
    order = (np.arange(n)[None, :] * p_count + np.arange(p_count)[:, None]).ravel()
    return stacked[order]
