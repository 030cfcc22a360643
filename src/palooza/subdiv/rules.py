"""Catmull-Clark subdivision rules: the masks, with no mesh in sight (OpenSubdiv's Sdc).

Smooth, crease and corner vertex masks, the fractional blend between rules as
sharpness decays (Sdc's UNIFORM creasing method), and the edge masks, all over arrays.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

Floats = NDArray[np.float64]

SHARPNESS_INFINITE = 10.0  # Sdc::Crease::SHARPNESS_INFINITE: 10 or more never decays

SMOOTH, CREASE, CORNER = 0, 1, 2


def decay(sharpness: ArrayLike) -> Floats:
    """Sharpness one level down (UNIFORM method): ``s - 1`` floored at 0; infinite stays."""
    s = np.asarray(sharpness, dtype=float)
    return np.where(s >= SHARPNESS_INFINITE, s, np.maximum(s - 1.0, 0.0))


def vertex_rule(vertex_sharpness: NDArray[np.float64], sharp_edge_count: NDArray[np.int64]
                ) -> NDArray[np.int64]:
    """Sdc vertex rule: CORNER if the vertex is sharp or has 3+ sharp edges, CREASE
    with exactly 2 sharp edges, SMOOTH otherwise (a dart, 1 sharp edge, is smooth)."""
    rule = np.where(sharp_edge_count == 2, CREASE, SMOOTH)
    return np.where((vertex_sharpness > 0) | (sharp_edge_count > 2), CORNER, rule)


def vertex_masks(rule: NDArray[np.int64], valence: NDArray[np.int64]
                 ) -> tuple[Floats, Floats, Floats, Floats]:
    """Weights of the vertex-point mask of each rule.

    rule: (n,) SMOOTH / CREASE / CORNER; valence: (n,) incident edges.
    Returns ``(w_self, w_neighbour, w_face, w_crease)``: the weight of the vertex, of
    every edge neighbour, of every incident face's centroid, and extra weight on the
    two crease neighbours. Smooth: ``(n - 2) / n``, ``1 / n**2``, ``1 / n**2``
    (Catmull & Clark 1978); crease: 3/4 and 1/8 on the crease neighbours; corner: 1.
    """
    n = np.maximum(np.asarray(valence, dtype=float), 1.0)
    smooth = rule == SMOOTH
    w_self = np.select([smooth, rule == CREASE], [(n - 2.0) / n, 0.75], 1.0)
    w_ring = np.where(smooth, 1.0 / n**2, 0.0)
    w_crease = np.where(rule == CREASE, 0.125, 0.0)
    return w_self, w_ring, w_ring.copy(), w_crease


def fractional_weight(parent_vertex: NDArray[np.float64], child_vertex: NDArray[np.float64],
                      parent_edges: NDArray[np.float64], child_edges: NDArray[np.float64],
                      edge_vertex: NDArray[np.intp]) -> Floats:
    """Weight of the parent rule where a vertex's rule changes between levels (Sdc).

    The average sharpness of the vertex and incident edges that drop to zero at this
    level, at most 1 (``Sdc::Crease::ComputeFractionalWeightAtVertex``).
    parent_vertex, child_vertex: (n,) vertex sharpness before and after decay.
    parent_edges, child_edges: (m,) incident edge sharpness before and after decay,
    one entry per (vertex, incident edge) pair; edge_vertex: (m,) its vertex.
    """
    n = len(parent_vertex)
    v_drop = (parent_vertex > 0) & (child_vertex <= 0)
    e_drop = (parent_edges > 0) & (child_edges <= 0)
    total = np.where(v_drop, parent_vertex, 0.0) + np.bincount(
        edge_vertex, np.where(e_drop, parent_edges, 0.0), minlength=n
    )
    count = v_drop + np.bincount(edge_vertex, e_drop, minlength=n)
    return np.minimum(total / np.maximum(count, 1), 1.0)


def edge_masks(sharpness: NDArray[np.float64]) -> tuple[Floats, Floats]:
    """Weights ``(w_end, w_face)`` of an interior edge point on each end vertex and on
    each of the two face centroids: smooth 1/4 and 1/4, sharp (s >= 1) 1/2 and 0,
    and the linear blend ``s * sharp + (1 - s) * smooth`` for 0 < s < 1."""
    s = np.clip(np.asarray(sharpness, dtype=float), 0.0, 1.0)
    return 0.25 + 0.25 * s, 0.25 * (1.0 - s)
