"""Discrete differential operators on triangle meshes, as scipy.sparse matrices.

Cotangent Laplacian, lumped mass matrix, uniform (umbrella) Laplacian, vertex normals and
mean curvature over plain ``V`` (n, 3), ``F`` (m, 3) arrays, in the manner of libigl.
"""

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from palooza.dent.arrays import Points, Triangles


def cotangent_laplacian(V: Points, F: Triangles) -> sp.csr_matrix:
    """(n, n) symmetric cotangent Laplacian L, with (L x)_i = sum_j w_ij (x_j - x_i).

    w_ij = (cot a_ij + cot b_ij) / 2 over the two angles opposite edge ij (Pinkall &
    Polthier 1993; Meyer et al. 2003). L is negative semi-definite; L @ V is the mean
    curvature normal integrated over each vertex's area, -2 H n A.
    """
    n = len(V)
    rows, cols, vals = [], [], []
    for k in range(3):
        i, j, o = F[:, (k + 1) % 3], F[:, (k + 2) % 3], F[:, k]
        u, v = V[i] - V[o], V[j] - V[o]
        cot = np.sum(u * v, axis=1) / np.linalg.norm(np.cross(u, v), axis=1)
        rows += [i, j]
        cols += [j, i]
        vals += [0.5 * cot, 0.5 * cot]
    W = sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(n, n)).tocsr()
    return W - sp.diags(np.asarray(W.sum(axis=1)).ravel())


def mass_matrix(V: Points, F: Triangles, kind: str = "barycentric") -> sp.dia_matrix:
    """(n, n) diagonal lumped mass: each vertex's share of the area of its triangles.

    kind: ``"barycentric"``, a third of each triangle; or ``"voronoi"``, the mixed
    Voronoi area of Meyer et al. 2003 ("Discrete differential-geometry operators for
    triangulated 2-manifolds"): the circumcentric share of a non-obtuse triangle, and of
    an obtuse one half the area to its obtuse corner and a quarter to the others
    (libigl's default mass matrix for triangles, ``igl.massmatrix(V, F)``).
    """
    P = V[F]
    area = 0.5 * np.linalg.norm(np.cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0]), axis=1)
    if kind == "barycentric":
        share = np.repeat(area[:, None] / 3.0, 3, axis=1)
    elif kind == "voronoi":
        # Edge k runs between the corners other than k; dot[:, k] is the dot product of
        # corner k's two edges, |a| |b| cos, so its cotangent is dot / (2 area).
        edge = P[:, [2, 0, 1]] - P[:, [1, 2, 0]]
        length2 = np.sum(edge * edge, axis=2)
        dot = -np.stack([np.sum(edge[:, (k + 1) % 3] * edge[:, (k + 2) % 3], axis=1)
                         for k in range(3)], axis=1)
        cot = dot / (2.0 * area[:, None])
        # Corner k's circumcentric share: each of its edges squared times the cotangent
        # of the corner opposite it, over 8.
        share = (length2[:, [2, 0, 1]] * cot[:, [2, 0, 1]]
                 + length2[:, [1, 2, 0]] * cot[:, [1, 2, 0]]) / 8.0
        obtuse = dot < 0.0
        any_obtuse = obtuse.any(axis=1)
        share[any_obtuse] = np.where(obtuse[any_obtuse], 0.5, 0.25) * area[any_obtuse, None]
    else:
        raise ValueError(f"unknown mass matrix kind {kind!r}")
    return sp.diags(np.bincount(F.ravel(), weights=share.ravel(), minlength=len(V)))


def uniform_laplacian(A: sp.spmatrix) -> sp.spmatrix:
    """(n, n) umbrella Laplacian from adjacency A: (L x)_i = mean of neighbours - x_i."""
    degree = np.asarray(A.sum(axis=1)).ravel()
    inv = sp.diags(1.0 / np.maximum(degree, 1.0))
    return inv @ A - sp.diags((degree > 0).astype(np.float64))


def vertex_normals(V: Points, F: Triangles) -> Points:
    """(n, 3) unit vertex normals, the area-weighted mean of the incident face normals."""
    fn = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    # Per coordinate, a bincount of the corners (half the time of np.add.at).
    corners, weights = F.ravel(), np.repeat(fn, 3, axis=0)
    N = np.stack([np.bincount(corners, weights[:, k], minlength=len(V)) for k in range(3)],
                 axis=1)
    length = np.linalg.norm(N, axis=1, keepdims=True)
    return N / np.where(length > 0.0, length, 1.0)


def mean_curvature(V: Points, L: sp.spmatrix, M: sp.dia_matrix,
                   N: Points) -> NDArray[np.float64]:
    """(n,) signed mean curvature H = -(M^-1 L V) . N / 2 (positive on a sphere, outward N)."""
    kappa = (L @ V) / M.diagonal()[:, None]
    return -0.5 * np.sum(kappa * N, axis=1)
