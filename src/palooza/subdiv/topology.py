"""Polygon-mesh topology as half-edge arrays, and validation of UsdGeomMesh input.

Built with numpy sorting (no loops over faces) once per refinement level; refinement,
patch building and tessellation walk these arrays (OpenSubdiv's Vtr layer).
"""

from dataclasses import dataclass

import numpy as np

from palooza.errors import PaloozaError


@dataclass(frozen=True)
class Topology:
    """Half-edges of a polygon mesh: half-edge ``h`` is face-vertex ``h`` of the flat
    face-vertex list, from ``vert[h]`` to ``vert[next[h]]`` inside ``face[h]``.

    counts, offsets: (F,), (F + 1,) face sizes and their starts in the flat list.
    vert, face, next, prev: (H,) per half-edge; twin: (H,) the opposite half-edge or -1
    on a boundary; edge: (H,) edge id; edges: (E, 2) end vertices of each edge;
    edge_faces: (E,) 1 (boundary) or 2; n_vertices: vertex count.
    """

    counts: np.ndarray
    offsets: np.ndarray
    vert: np.ndarray
    face: np.ndarray
    next: np.ndarray
    prev: np.ndarray
    twin: np.ndarray
    edge: np.ndarray
    edges: np.ndarray
    edge_faces: np.ndarray
    n_vertices: int

    @property
    def n_faces(self):
        return len(self.counts)

    def dest(self, h):
        """End vertex of half-edges ``h``."""
        return self.vert[self.next[h]]

    def vertex_faces(self):
        """(V,) number of faces around each vertex."""
        return np.bincount(self.vert, minlength=self.n_vertices)

    def vertex_edges(self):
        """(V,) number of edges at each vertex."""
        return np.bincount(self.edges.ravel(), minlength=self.n_vertices)


def build_topology(counts, indices, n_vertices):
    """Half-edge :class:`Topology` of faces given as USD ``faceVertexCounts`` and
    ``faceVertexIndices``; raises :class:`PaloozaError` on non-manifold edges (more
    than two faces) or faces of opposite orientation across an edge."""
    counts = np.asarray(counts, dtype=np.int64)
    vert = np.asarray(indices, dtype=np.int64)
    offsets = np.concatenate(([0], np.cumsum(counts)))
    face = np.repeat(np.arange(len(counts)), counts)
    local = np.arange(len(vert)) - offsets[face]
    nxt = offsets[face] + (local + 1) % counts[face]
    prv = offsets[face] + (local - 1) % counts[face]
    dst = vert[nxt]
    lo, hi = np.minimum(vert, dst), np.maximum(vert, dst)
    keys, edge, edge_count = np.unique(lo * n_vertices + hi, return_inverse=True,
                                       return_counts=True)
    edge = edge.ravel()
    if np.any(edge_count > 2):
        e = int(np.flatnonzero(edge_count > 2)[0])
        a, b = divmod(int(keys[e]), n_vertices)
        raise PaloozaError(
            f"non-manifold mesh: edge ({a}, {b}) is shared by {edge_count[e]} faces "
            "(at most 2 allowed)"
        )
    order = np.argsort(edge, kind="stable")
    starts = np.concatenate(([0], np.cumsum(edge_count)))[:-1]
    first, second = order[starts], order[np.minimum(starts + 1, len(order) - 1)]
    paired = edge_count == 2
    twin = np.full(len(vert), -1, dtype=np.int64)
    twin[first[paired]] = second[paired]
    twin[second[paired]] = first[paired]
    flipped = paired & (vert[first] == vert[second])
    if np.any(flipped):
        e = int(np.flatnonzero(flipped)[0])
        raise PaloozaError(
            f"inconsistent face orientation: faces {face[first[e]]} and {face[second[e]]} "
            f"run edge ({vert[first[e]]}, {dst[first[e]]}) the same way"
        )
    edges = np.stack(divmod(keys, n_vertices), axis=1)
    return Topology(counts, offsets, vert, face, nxt, prv, twin, edge, edges, edge_count,
                    int(n_vertices))


def validate_mesh(points, counts, indices):
    """Check UsdGeomMesh arrays; return them as float64 (n, 3), int64, int64.

    Raises :class:`PaloozaError` naming the problem and where: points not (n, 3) or
    not finite, faces with fewer than 3 vertices, counts not summing to the index
    count, indices out of range, a face using a vertex twice.
    """
    points = np.asarray(points, dtype=float)
    counts = np.asarray(counts).astype(np.int64).ravel()
    indices = np.asarray(indices).astype(np.int64).ravel()
    if points.ndim != 2 or points.shape[1] != 3:
        raise PaloozaError(f"points must be an (n, 3) array, got shape {points.shape}")
    bad = ~np.isfinite(points).all(axis=1)
    if np.any(bad):
        raise PaloozaError(f"point {int(np.flatnonzero(bad)[0])} is not finite (NaN or inf)")
    if len(counts) == 0:
        raise PaloozaError("mesh has no faces")
    if np.any(counts < 3):
        f = int(np.flatnonzero(counts < 3)[0])
        raise PaloozaError(f"face {f} has {counts[f]} vertices (at least 3 needed)")
    if counts.sum() != len(indices):
        raise PaloozaError(
            f"faceVertexCounts sum to {counts.sum()} but there are {len(indices)} "
            "faceVertexIndices"
        )
    out = (indices < 0) | (indices >= len(points))
    if np.any(out):
        i = int(np.flatnonzero(out)[0])
        raise PaloozaError(
            f"faceVertexIndices[{i}] = {indices[i]} is out of range for {len(points)} points"
        )
    face = np.repeat(np.arange(len(counts)), counts)
    order = np.lexsort((indices, face))
    dup = (face[order][1:] == face[order][:-1]) & (indices[order][1:] == indices[order][:-1])
    if np.any(dup):
        k = order[int(np.flatnonzero(dup)[0])]
        raise PaloozaError(f"face {face[k]} uses vertex {indices[k]} more than once")
    return points, counts, indices


def check_manifold_vertices(topo):
    """Raise :class:`PaloozaError` at a vertex whose faces form more than one fan
    (a "bowtie"): such a vertex has two or more boundary edges more than a fan has."""
    used = topo.vertex_faces() > 0
    gap = topo.vertex_edges() - topo.vertex_faces()
    bad = used & (gap > 1)
    if np.any(bad):
        v = int(np.flatnonzero(bad)[0])
        raise PaloozaError(f"non-manifold vertex {v}: its faces do not form a single fan")
