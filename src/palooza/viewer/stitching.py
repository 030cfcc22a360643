"""Which shared edge each patch edge lies on, so the viewer can give both neighbours the
same edge level (crack-free adaptive tessellation across patches of any size).

A key is a control-mesh edge, a spoke inside a quad-split n-gon, or a line of patch
boundaries inside one ptex face; levels are densities per unit length of the key.
"""

import numpy as np

from palooza.subdiv.patches import PatchTable


def ptex_sides(face_vertex_counts, face_vertex_indices):
    """Key and shift of the four sides (v=0, u=1, v=1, u=0) of every ptex face.

    Ptex faces follow OpenSubdiv's ``Far::PtexIndices``: a quad's (u, v) runs from its
    first vertex along its first edge; an n-gon is split into one quad per corner
    (corner, next edge midpoint, centre, previous edge midpoint). Returns
    ``(key, shift)``, each (n_ptex, 4): control-mesh edges are keys ``0..n_edges-1``,
    n-gon spokes follow; ``shift`` is log2(key length / side length): 1 for the half
    edges of n-gon corners.
    """
    counts = np.asarray(face_vertex_counts, dtype=np.int64)
    verts = np.asarray(face_vertex_indices, dtype=np.int64)
    start = np.concatenate([[0], np.cumsum(counts)[:-1]])
    corner = np.arange(len(verts))
    face = np.repeat(np.arange(len(counts)), counts)
    local = corner - start[face]
    nxt = start[face] + (local + 1) % counts[face]
    prv = start[face] + (local - 1) % counts[face]
    pairs = np.sort(np.stack([verts, verts[nxt]], axis=1), axis=1)
    _, edge = np.unique(pairs, axis=0, return_inverse=True)
    edge = edge.reshape(-1)
    n_edges = edge.max() + 1 if len(edge) else 0
    quad = counts[face] == 4
    first = quad & (local == 0)
    q = start[face[first]]
    quad_key = np.stack([edge[q], edge[q + 1], edge[q + 2], edge[q + 3]], axis=1)
    # Spoke of corner c joins its next edge's midpoint to the centre.
    spoke = n_edges + corner
    ngon_key = np.stack([edge[~quad], spoke[~quad], spoke[prv[~quad]], edge[prv[~quad]]], axis=1)
    ngon_shift = np.tile([1, 0, 0, 1], (len(ngon_key), 1))
    # Ptex order: faces in order, one ptex face per quad, one per corner otherwise.
    order = np.argsort(np.concatenate([start[face[first]], corner[~quad]]))
    key = np.concatenate([quad_key, ngon_key])[order]
    shift = np.concatenate([np.zeros_like(quad_key), ngon_shift])[order]
    return key.astype(np.int64), shift.astype(np.int64)


def edge_tables(table: PatchTable, face_vertex_counts, face_vertex_indices):
    """Stitching tables of a patch table over the mesh's ptex faces.

    Returns ``(edge_key, edge_shift, key_count)``: (n_patches, 4) int32 key of the
    edges t=0, s=1, t=1, s=0 of each patch, the log2 of the key's length over the
    patch edge's, and the number of keys (consecutive from 0).
    """
    side_key, side_shift = ptex_sides(face_vertex_counts, face_vertex_indices)
    depth = np.rint(-np.log2(table.size)).astype(np.int64)
    max_depth = int(depth.max()) if len(depth) else 0
    grid = 1 << max_depth
    u0 = np.rint(table.origin[:, 0] * grid).astype(np.int64)
    v0 = np.rint(table.origin[:, 1] * grid).astype(np.int64)
    h = grid >> depth
    # Each patch edge: the line it lies on (axis 0: v = c, axis 1: u = c) and its ptex side.
    line = np.stack([v0, u0 + h, v0 + h, u0], axis=1)
    axis = np.array([0, 1, 0, 1])
    on_side = np.stack([v0 == 0, u0 + h == grid, v0 + h == grid, u0 == 0], axis=1)
    face = np.asarray(table.face, dtype=np.int64)[:, None]
    n_side_keys = int(side_key.max()) + 1 if side_key.size else 0
    inner = np.stack(np.broadcast_arrays(face, axis[None, :], line), axis=-1)[~on_side]
    _, inner_key = np.unique(inner, axis=0, return_inverse=True)
    key = np.empty((len(table), 4), dtype=np.int64)
    shift = np.empty((len(table), 4), dtype=np.int64)
    faces = np.broadcast_to(face, key.shape)[on_side]
    sides = np.broadcast_to(np.arange(4), key.shape)[on_side]
    depths = np.broadcast_to(depth[:, None], key.shape)
    key[on_side] = side_key[faces, sides]
    shift[on_side] = side_shift[faces, sides] + depths[on_side]
    key[~on_side] = n_side_keys + inner_key.reshape(-1)
    shift[~on_side] = depths[~on_side]
    used, compact = np.unique(key, return_inverse=True)
    return compact.reshape(key.shape).astype(np.int32), shift.astype(np.int32), len(used)
