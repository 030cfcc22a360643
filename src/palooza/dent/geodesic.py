"""The talk's dent pulling, faithfully: fairing weighted by maximal-curvature geodesics.

Goldberg & Pinskiy, *Rhino-Palooza* (SIGGRAPH 2009 talk), section 4. Geodesics are
traced with geometry-central's tracer (potpourri3d.GeodesicTracer) over the dent region.
"""

import numpy as np
import potpourri3d as pp3d
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

from palooza.dent.arrays import Mask, Points, Triangles
from palooza.dent.operators import mass_matrix, vertex_normals
from palooza.polymesh import adjacency, rings


def tangent_frames(N: Points) -> tuple[Points, Points]:
    """Two (n, 3) unit tangent vectors completing each unit normal to an orthonormal frame."""
    helper = np.where(np.abs(N[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
    T1 = np.cross(N, helper)
    T1 /= np.linalg.norm(T1, axis=1, keepdims=True)
    return T1, np.cross(N, T1)


def total_curvature(polyline: ArrayLike, tol: float = 1e-9) -> float:
    """Total curvature of a polyline in space: the sum of its turning angles.

    Segments shorter than ``tol`` times the polyline's length (edge crossings at
    vertices) are dropped so they do not produce spurious angles.
    """
    seg = np.diff(polyline, axis=0)
    length = np.linalg.norm(seg, axis=1)
    keep = length > tol * max(length.sum(), 1e-300)
    seg = seg[keep] / length[keep, None]
    if len(seg) < 2:
        return 0.0
    return float(np.sum(np.arccos(np.clip(np.sum(seg[1:] * seg[:-1], axis=1), -1.0, 1.0))))


def dent_directions(V: Points, F: Triangles, vertices: NDArray[np.intp], length: float,
                    directions: int = 8) -> tuple[Points, NDArray[np.float64]]:
    """For each vertex, the tangent direction of the geodesic of largest total curvature.

    Through every vertex in ``vertices`` a geodesic is traced both ways along each of
    ``directions`` tangent directions spread over half a turn, ``length`` (arc length,
    stage units) each way, on the mesh V, F (traces stop at its border). The direction
    whose curve turns the most spans the dent's valley: it is the dent's orientation at
    that vertex (the talk's max over gamma of the integral of kappa). Returns (k, 3) unit
    vectors and the (k,) maximal total curvatures.
    """
    tracer = pp3d.GeodesicTracer(V, F)
    T1, T2 = tangent_frames(vertex_normals(V, F)[vertices])
    best = np.zeros((len(vertices), 3))
    best_k = np.full(len(vertices), -1.0)
    for angle in np.pi * np.arange(directions) / directions:
        D = np.cos(angle) * T1 + np.sin(angle) * T2
        for row, v in enumerate(vertices):
            ahead = tracer.trace_geodesic_from_vertex(int(v), length * D[row])
            behind = tracer.trace_geodesic_from_vertex(int(v), -length * D[row])
            k = total_curvature(np.concatenate((behind[::-1], ahead[1:])))
            if k > best_k[row]:
                best_k[row], best[row] = k, D[row]
    return best, best_k


def trace_length(V: Points, F: Triangles, free: Mask) -> float:
    """Default trace length each way: half the radius of a disc with the region's area."""
    return 0.5 * float(np.sqrt(mass_matrix(V, F).diagonal()[free].sum() / np.pi))


def geodesic_pull(V: Points, F: Triangles, free: Mask, iterations: int = 30,
                  directions: int = 8, refresh: int = 5, step: float = 0.5,
                  sharpness: float = 2.0, length: float | None = None) -> Points:
    """Pull a dent by averaging each free vertex with neighbours aligned with its geodesic.

    The talk's method: every ``refresh`` iterations the dent's orientation at each free
    vertex is recomputed on the current surface with :func:`dent_directions`, tracing
    on the dented region (the free vertices and their first ring) so the geodesics lie
    on the dent. Each iteration then moves each free vertex ``step`` of the way to the
    weighted mean of its neighbours, with weight |cos a|^``sharpness`` for a neighbour
    whose edge makes the tangent-plane angle a with the geodesic: neighbours across the
    valley count, those along it hardly do. length: trace length each way, default
    :func:`trace_length` (longer traces pick up the facets' turning along the valley).
    """
    n = len(V)
    A = adjacency(F, n)
    (ring1,) = rings(A, free, 1)
    domain = free | ring1
    faces = F[domain[F].all(axis=1)]
    local = np.full(n, -1)
    used = np.unique(faces)
    local[used] = np.arange(len(used))
    idx = np.flatnonzero(free)
    if length is None:
        length = trace_length(V, F, free)
    rows, cols = A[idx].nonzero()
    i, j = idx[rows], cols
    X = V.copy()
    for it in range(iterations):
        if it % refresh == 0:
            t, _ = dent_directions(X[used], local[faces], local[idx], length, directions)
        N = vertex_normals(X, F)[i]
        e = X[j] - X[i]
        e -= np.sum(e * N, axis=1, keepdims=True) * N
        cos = np.abs(np.sum(e * t[rows], axis=1)) / np.maximum(np.linalg.norm(e, axis=1), 1e-300)
        W = sp.csr_matrix((cos ** sharpness + 1e-6, (rows, j)), shape=(len(idx), n))
        mean = (W @ X) / np.asarray(W.sum(axis=1))
        X[idx] += step * (mean - X[idx])
    return X
