"""Polygon-mesh topology as half-edge arrays (OpenSubdiv's Vtr layer).

Built with numpy sorting (no loops over faces) once per refinement level on the corner
and edge tables of :mod:`palooza.polymesh` (which also validates the input);
refinement, patch building and tessellation walk these arrays.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from palooza.polymesh import (
    check_edges,
    check_fans,
    check_orientation,
    corners,
    edge_table,
    face_offsets,
    twins,
)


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
    def n_faces(self) -> int:
        return len(self.counts)

    def dest(self, h: NDArray[np.integer[Any]] | int) -> NDArray[np.int64]:
        """End vertex of half-edges ``h``."""
        return self.vert[self.next[h]]

    def vertex_faces(self) -> NDArray[np.intp]:
        """(V,) number of faces around each vertex."""
        return np.bincount(self.vert, minlength=self.n_vertices)

    def vertex_edges(self) -> NDArray[np.intp]:
        """(V,) number of edges at each vertex."""
        return np.bincount(self.edges.ravel(), minlength=self.n_vertices)


def build_topology(counts: ArrayLike, indices: ArrayLike, n_vertices: int) -> Topology:
    """Half-edge :class:`Topology` of faces given as USD ``faceVertexCounts`` and
    ``faceVertexIndices``; raises :class:`PaloozaError` on non-manifold edges (more
    than two faces) or faces of opposite orientation across an edge
    (:func:`palooza.polymesh.check_edges`, :func:`palooza.polymesh.check_orientation`)."""
    counts = np.asarray(counts, dtype=np.int64)
    vert = np.asarray(indices, dtype=np.int64)
    face, nxt, prv = corners(counts)
    edges, edge, edge_count = edge_table(np.stack((vert, vert[nxt]), axis=1), n_vertices)
    check_edges(edges, edge_count)
    twin = twins(edge, edge_count)
    check_orientation(vert, nxt, face, twin)
    return Topology(counts, face_offsets(counts), vert, face, nxt, prv, twin, edge, edges,
                    edge_count, int(n_vertices))


def check_manifold_vertices(topo: Topology) -> None:
    """Raise :class:`PaloozaError` at a vertex whose faces form more than one fan (a
    "bowtie"; :func:`palooza.polymesh.check_fans`)."""
    check_fans(topo.vert, topo.next, topo.twin, topo.n_vertices)
