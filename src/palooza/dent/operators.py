"""Discrete differential operators on triangle meshes, as scipy.sparse matrices.

Cotangent Laplacian, lumped mass matrix, uniform (umbrella) Laplacian, vertex normals and
mean curvature over plain ``V`` (n, 3), ``F`` (m, 3) arrays, in the manner of libigl.
"""

import numpy as np
import scipy.sparse as sp


def cotangent_laplacian(V, F):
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


def mass_matrix(V, F):
    """(n, n) diagonal lumped mass: a third of the area of each vertex's triangles."""
    area = 0.5 * np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]),
                                axis=1)
    return sp.diags(np.bincount(F.ravel(), weights=np.repeat(area / 3.0, 3), minlength=len(V)))


def uniform_laplacian(A):
    """(n, n) umbrella Laplacian from adjacency A: (L x)_i = mean of neighbours - x_i."""
    degree = np.asarray(A.sum(axis=1)).ravel()
    inv = sp.diags(1.0 / np.maximum(degree, 1.0))
    return inv @ A - sp.diags((degree > 0).astype(np.float64))


def vertex_normals(V, F):
    """(n, 3) unit vertex normals, the area-weighted mean of the incident face normals."""
    fn = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    N = np.zeros_like(V)
    for k in range(3):
        np.add.at(N, F[:, k], fn)
    length = np.linalg.norm(N, axis=1, keepdims=True)
    return N / np.where(length > 0.0, length, 1.0)


def mean_curvature(V, L, M, N):
    """(n,) signed mean curvature H = -(M^-1 L V) . N / 2 (positive on a sphere, outward N)."""
    kappa = (L @ V) / M.diagonal()[:, None]
    return -0.5 * np.sum(kappa * N, axis=1)
