"""Ptex quads of a mesh and watertight grids of limit-surface samples over them.

Every ptex face (a quad, or one corner's quad of a polygon) is cut into a regular
(u, v) grid; samples on shared edges and corners are numbered once, by topology,
so the triangle mesh has no cracks and no duplicated vertices.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from palooza.subdiv.topology import build_topology

if TYPE_CHECKING:  # palooza.subdiv.mesh imports this module where it tessellates
    from palooza.subdiv.mesh import Mesh


def ptex_quads(mesh: Mesh) -> tuple[NDArray[np.int64], Any, NDArray[np.int64]]:
    """The ptex faces as quads over base points, edge midpoints and centroids.

    Returns ``(quads (Q, 4), stencil (n, n_points), face (Q,))``: quad corners in
    ptex order ((0,0), (1,0), (1,1), (0,1)) as rows of ``stencil`` (points, then
    polygon centroids, then midpoints of polygon edges), and each quad's ptex face.
    A polygon's corner k gives ``[v_k, mid(v_k v_k+1), centroid, mid(v_k-1 v_k)]``.
    """
    t = mesh.topology
    n_points = len(mesh.points)
    quad_face = t.counts == 4
    poly = np.flatnonzero(~quad_face)
    h_poly = np.flatnonzero(~quad_face[t.face])
    edges = np.unique(t.edge[h_poly])
    centroid = np.full(t.n_faces, -1)
    centroid[poly] = n_points + np.arange(len(poly))
    mid = np.full(len(t.edges), -1)
    mid[edges] = n_points + len(poly) + np.arange(len(edges))
    rows = [sp.identity(n_points, format="csr")]
    fh = np.flatnonzero(np.isin(t.face, poly))
    rows.append(sp.csr_matrix((1.0 / t.counts[t.face[fh]], (centroid[t.face[fh]] - n_points,
                               t.vert[fh])), shape=(len(poly), n_points)))
    rows.append(sp.csr_matrix((np.full(2 * len(edges), 0.5),
                               (np.repeat(np.arange(len(edges)), 2), t.edges[edges].ravel())),
                              shape=(len(edges), n_points)))
    stencil = sp.vstack(rows).tocsr()
    h_quad = t.offsets[np.flatnonzero(quad_face)]
    quads = [t.vert[h_quad[:, None] + np.arange(4)]]
    faces = [mesh.ptex_start[quad_face]]
    quads.append(np.stack([t.vert[h_poly], mid[t.edge[h_poly]], centroid[t.face[h_poly]],
                           mid[t.edge[t.prev[h_poly]]]], 1))
    faces.append(mesh.ptex_start[t.face[h_poly]] + (h_poly - t.offsets[t.face[h_poly]]))
    all_quads, all_faces = np.concatenate(quads), np.concatenate(faces)
    order = np.argsort(all_faces)
    return all_quads[order], stencil, all_faces[order]


def ptex_grid(mesh: Mesh, level: int) -> tuple[NDArray[np.int64], NDArray[np.float64],
                                        NDArray[np.float64], NDArray[np.int64]]:
    """Grid samples over the non-hole ptex faces, ``2**level`` cells a side.

    Returns ``(face, u, v, triangles)``: one ptex location per unique sample and
    the triangles (counter-clockwise in (u, v), like the faces) indexing them.
    """
    quads, _, face = ptex_quads(mesh)
    keep = ~mesh.ptex_hole[face]
    quads, face = quads[keep], face[keep]
    n = 1 << level
    topo = build_topology(np.full(len(quads), 4), quads.ravel(), int(quads.max()) + 1)
    n_q = len(quads)
    i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="xy")
    ids = np.empty((n_q, n + 1, n + 1), dtype=np.int64)  # [quad, j, i]
    ids[:] = topo.n_vertices + 2 * (len(topo.edges) + 1) * n + (
        np.arange(n_q)[:, None, None] * (n + 1) ** 2 + j * (n + 1) + i)
    edge_base = topo.n_vertices
    sides = ((0, j == 0, i), (1, i == n, j), (2, j == n, n - i), (3, i == 0, n - j))
    for k, on_side, along in sides:
        h = 4 * np.arange(n_q) + k
        e = topo.edge[h]
        forward = topo.edges[e, 0] == topo.vert[h]
        pos = np.where(forward[:, None, None], along[None], n - along[None])
        side_ids = edge_base + e[:, None, None] * (n + 1) + pos
        ids = np.where(on_side[None], side_ids, ids)
    corner_ij = ((0, 0), (n, 0), (n, n), (0, n))
    for k, (ci, cj) in enumerate(corner_ij):
        ids[:, cj, ci] = quads[:, k]
    uniq, first, inverse = np.unique(ids.ravel(), return_index=True, return_inverse=True)
    inverse = inverse.reshape(ids.shape)
    q_of = first // (n + 1) ** 2
    rem = first % (n + 1) ** 2
    u = (rem % (n + 1)) / n
    v = (rem // (n + 1)) / n
    a = inverse[:, :-1, :-1]
    b = inverse[:, :-1, 1:]
    c = inverse[:, 1:, 1:]
    d = inverse[:, 1:, :-1]
    triangles = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3),
                                np.stack([a, c, d], -1).reshape(-1, 3)])
    return face[q_of], u, v, triangles
