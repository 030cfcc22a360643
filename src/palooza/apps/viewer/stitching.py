"""Which shared edge each patch edge lies on, so the viewer can give both neighbours the
same edge level (crack-free adaptive tessellation across patches of any size).

Patch edges lie on carriers (control-mesh edges, spokes inside quad-split n-gons, lines
of patch boundaries inside a ptex face). A key is a stretch of a carrier between points
where patch edges end on both of its sides: one patch edge on one side, one or more on
the other (the isolated patches form dyadic quadtrees), sharing one level lattice.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from palooza.subdiv.patches import PatchTable

Ints = NDArray[np.int64]
Floats = NDArray[np.float64]

# Ptex corners at the two ends of sides v=0, u=1, v=1, u=0 (their parameter runs 0 -> 1).
_SIDE_ENDS = np.array([[0, 1], [1, 2], [3, 2], [0, 3]])
# The polygon edge each side lies on, as the polygon's corner the edge starts from.
_QUAD_SIDE_EDGE = np.array([0, 1, 2, 3])


def ptex_sides(face_vertex_counts: ArrayLike,
               face_vertex_indices: ArrayLike) -> tuple[Ints, Ints, Floats, Floats]:
    """Where the four sides (v=0, u=1, v=1, u=0) of every ptex face lie.

    Ptex faces follow OpenSubdiv's ``Far::PtexIndices``: a quad's (u, v) runs from its
    first vertex along its first edge; an n-gon is split into one quad per corner
    (corner, next edge midpoint, centre, previous edge midpoint). Returns
    ``(carrier, side, offset, scale)``, each (n_ptex, 4): control-mesh edges are
    carriers ``0..n_edges-1`` (parameter from the lower vertex index to the higher),
    spokes of n-gons follow (from the edge midpoint to the centre); ``side`` (0 or 1)
    tells the two faces along a carrier apart; a ptex side's parameter p lies at
    ``offset + scale * p`` on its carrier.
    """
    counts = np.asarray(face_vertex_counts, dtype=np.int64)
    verts = np.asarray(face_vertex_indices, dtype=np.int64)
    start = np.concatenate([[0], np.cumsum(counts)[:-1]])
    corner = np.arange(len(verts))
    face = np.repeat(np.arange(len(counts)), counts)
    local = corner - start[face]
    nxt = start[face] + (local + 1) % counts[face]
    prv = start[face] + (local - 1) % counts[face]
    _, edge = np.unique(np.sort(np.stack([verts, verts[nxt]], 1), 1), axis=0, return_inverse=True)
    edge = edge.reshape(-1)
    n_edges = int(edge.max()) + 1 if len(edge) else 0
    forward = verts < verts[nxt]  # the polygon runs along its edge from the lower vertex

    quad = counts[face] == 4
    q = start[face[quad & (local == 0)]]
    quad_corners = q[:, None] + np.arange(4)
    q_edge = quad_corners[:, _QUAD_SIDE_EDGE]
    a, b = verts[quad_corners[:, _SIDE_ENDS[:, 0]]], verts[quad_corners[:, _SIDE_ENDS[:, 1]]]
    quad_rows = (
        edge[q_edge],
        np.where(forward[q_edge], 0, 1),
        np.where(a < b, 0.0, 1.0),
        np.where(a < b, 1.0, -1.0),
    )

    c = corner[~quad]
    p = prv[~quad]
    ones, zeros = np.ones(len(c)), np.zeros(len(c), dtype=np.int64)
    # Side v=0 runs from the corner along half its next edge, u=0 along half its previous
    # edge; u=1 and v=1 run along the spokes of the next and previous edges.
    from_low_next = verts[c] < verts[nxt[~quad]]
    from_low_prev = verts[c] < verts[p]
    ngon_rows = (
        np.stack([edge[c], n_edges + c, n_edges + p, edge[p]], 1),
        np.stack([np.where(forward[c], 0, 1), zeros, zeros + 1, np.where(forward[p], 0, 1)], 1),
        np.stack(
            [
                np.where(from_low_next, 0.0, 1.0),
                0 * ones,
                0 * ones,
                np.where(from_low_prev, 0.0, 1.0),
            ],
            1,
        ),
        np.stack(
            [np.where(from_low_next, 0.5, -0.5), ones, ones, np.where(from_low_prev, 0.5, -0.5)], 1
        ),
    )
    order = np.argsort(np.concatenate([q, c]))
    carrier, side, offset, scale = (np.concatenate([x, y])[order]
                                    for x, y in zip(quad_rows, ngon_rows, strict=True))
    return carrier, side, offset, scale


def edge_tables(table: PatchTable, face_vertex_counts: ArrayLike, face_vertex_indices: ArrayLike
                ) -> tuple[NDArray[np.int32], NDArray[np.int32], int]:
    """Stitching tables of a patch table over the mesh's ptex faces.

    Returns ``(edge_key, edge_shift, key_count)``: (n_patches, 4) int32 key of the
    edges t=0, s=1, t=1, s=0 of each patch, the log2 of the key's length over the
    patch edge's, and the number of keys (consecutive from 0).
    """
    carrier, side, offset, scale = ptex_sides(face_vertex_counts, face_vertex_indices)
    n_patches = len(table)
    depth = np.rint(-np.log2(table.size)).astype(np.int64)
    unit = 1 << (int(depth.max(initial=0)) + 1)  # carrier positions in units of 1/unit
    face = np.asarray(table.face, dtype=np.int64)
    u0, v0, h = table.origin[:, 0], table.origin[:, 1], table.size
    # Each patch edge: the ptex line it lies on (v = const or u = const), its extent
    # along that line, which side of the line the patch is on, and its ptex side if any.
    line = np.stack([v0, u0 + h, v0 + h, u0], 1)
    lo = np.stack([u0, v0, u0, v0], 1)
    on_side = np.stack([v0 == 0, u0 + h == 1, v0 + h == 1, u0 == 0], 1)
    inner_side = np.broadcast_to(np.array([1, 0, 0, 1]), (n_patches, 4))
    sides = np.broadcast_to(np.arange(4), (n_patches, 4))
    faces = np.broadcast_to(face[:, None], (n_patches, 4))

    n_fixed = int(carrier.max(initial=-1)) + 1
    inner = np.stack([faces, sides % 2, np.rint(line * unit).astype(np.int64)], -1)[~on_side]
    _, inner_id = np.unique(inner, axis=0, return_inverse=True)
    c = np.empty((n_patches, 4), dtype=np.int64)
    s = np.empty((n_patches, 4), dtype=np.int64)
    x0 = np.empty((n_patches, 4))
    x1 = np.empty((n_patches, 4))
    f, e = faces[on_side], sides[on_side]
    c[on_side], s[on_side] = carrier[f, e], side[f, e]
    a = offset[f, e] + scale[f, e] * lo[on_side]
    b = offset[f, e] + scale[f, e] * (lo[on_side] + np.broadcast_to(h[:, None], c.shape)[on_side])
    x0[on_side], x1[on_side] = np.minimum(a, b), np.maximum(a, b)
    c[~on_side], s[~on_side] = n_fixed + inner_id.reshape(-1), inner_side[~on_side]
    x0[~on_side] = lo[~on_side]
    x1[~on_side] = (lo + h[:, None])[~on_side]
    start = np.rint(x0 * unit).astype(np.int64)
    stop = np.rint(x1 * unit).astype(np.int64)

    # Join points: positions where patch edges end on every side present on the carrier.
    span = 2 * unit + 1
    code = c * span
    ends = np.concatenate([(code + start).ravel(), (code + stop).ravel()])
    end_side = np.concatenate([s.ravel(), s.ravel()])
    point_side = np.unique(np.stack([ends, end_side], 1), axis=0)
    carrier_side = np.unique(np.stack([ends // span, end_side], 1), axis=0)
    sides_of = np.bincount(carrier_side[:, 0], minlength=int(c.max(initial=0)) + 1)
    points, per_point = np.unique(point_side[:, 0], return_counts=True)
    joins = points[per_point == sides_of[points // span]]
    first = np.searchsorted(joins, (code + start).ravel(), side="right") - 1
    key_len = joins[first + 1] - joins[first]
    shift = np.rint(np.log2(key_len / (stop - start).ravel())).astype(np.int64)
    _, key = np.unique(first, return_inverse=True)
    return (
        key.reshape(n_patches, 4).astype(np.int32),
        shift.reshape(n_patches, 4).astype(np.int32),
        int(key.max(initial=-1)) + 1,
    )
