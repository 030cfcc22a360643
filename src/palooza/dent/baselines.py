"""Classical smoothing and fairing baselines for dent pulling, over plain V, F arrays.

Each function moves only the vertices of the boolean mask ``free`` and keeps the others
fixed (the surroundings are boundary conditions); ``iterations`` sets how far it goes.
:func:`delta_mush` also needs the rest pose the frame was deformed from.
"""

import numpy as np
from numpy.typing import ArrayLike
from scipy.sparse.linalg import splu

from palooza.dent.arrays import Mask, Points, Triangles
from palooza.dent.fairing import polyharmonic_fill
from palooza.dent.operators import (
    cotangent_laplacian,
    mass_matrix,
    uniform_laplacian,
    vertex_normals,
)
from palooza.errors import PaloozaError
from palooza.polymesh import adjacency, border_vertices


def laplacian_smooth(V: Points, F: Triangles, free: Mask, iterations: int = 10,
                     step: float = 0.5) -> Points:
    """Iterative uniform Laplacian smoothing (umbrella operator, Taubin 1995 with mu = 0).

    Each iteration moves every free vertex ``step`` (0..1] of the way to the mean of its
    neighbours. On a dent it fills the valley slowly from the rim while widening it; on a
    fixed planar rim it converges to the plane.
    """
    U = uniform_laplacian(adjacency(F, len(V)))
    X = V.copy()
    for _ in range(iterations):
        X[free] += step * (U @ X)[free]
    return X


def taubin_smooth(V: Points, F: Triangles, free: Mask, iterations: int = 10, lam: float = 0.5,
                  mu: float = -0.53) -> Points:
    """Taubin's lambda|mu smoothing (Taubin 1995, "A signal processing approach to fairing").

    Each iteration is a shrinking step ``lam`` > 0 then an inflating step ``mu`` < -lam
    of the uniform Laplacian, a low-pass filter that removes high frequencies without
    the shrinkage of plain Laplacian smoothing. iterations: number of lam|mu pairs.
    """
    U = uniform_laplacian(adjacency(F, len(V)))
    X = V.copy()
    for _ in range(iterations):
        for factor in (lam, mu):
            X[free] += factor * (U @ X)[free]
    return X


def curvature_flow(V: Points, F: Triangles, free: Mask, iterations: int = 10,
                   step: float = 1.0) -> Points:
    """Implicit mean curvature flow with cotangent weights (Desbrun et al. 1999).

    Each iteration solves (M - dt L) X' = M X for the free vertices, with L and M
    rebuilt from the current surface and dt = ``step`` times the mean squared edge
    length of the fixed surroundings, so ``step`` is a time step in units of the mesh
    resolution. Stable for any step; flattens the dent and, given time, every curved
    part of the region too.
    """
    X = V.copy()
    dt = step * _mean_edge_squared(V, F[~free[F].any(axis=1)])
    fixed = ~free
    for _ in range(iterations):
        L, M = cotangent_laplacian(X, F), mass_matrix(X, F)
        A = (M - dt * L).tocsr()
        rhs = M @ X - A[:, fixed] @ X[fixed]
        X[free] = splu(A[free][:, free].tocsc()).solve(rhs[free])
    return X


def biharmonic_fill(V: Points, F: Triangles, free: Mask, iterations: int = 1) -> Points:
    """Fill the free vertices with the biharmonic surface over fixed surroundings.

    Solves L M^-1 L X = 0 on the free vertices with every other vertex fixed: the thin
    plate fairing of Botsch & Kobbelt 2004 and Jacobson et al. 2010 ("mixed finite
    elements for variational surface modeling"); the fill meets the surroundings with
    continuous position and tangent plane. L and M come from the input surface;
    iterations > 1 rebuild them from the previous fill and solve again.
    """
    return polyharmonic_fill(V, F, free, order=2, iterations=iterations)


def _mean_edge_squared(V, F):
    e = V[F[:, [1, 2, 0]]] - V[F]
    return float(np.mean(np.sum(e * e, axis=2)))


def delta_mush(V: Points, F: Triangles, free: Mask, rest: Points | None = None,
               iterations: int = 20, step: float = 0.5, pin_border: bool = False) -> Points:
    """Delta Mush (Mancewicz et al. 2014, "Delta Mush: smoothing deformations while
    preserving detail"): smooth the frame, then add back the rest pose's detail.

    rest: (n, 3) rest positions (required). See :class:`DeltaMush`; iterations, step
    and pin_border are its smoothing's.
    """
    if rest is None:
        raise PaloozaError("delta mush needs the rest pose: pull(..., rest=V_rest)")
    return DeltaMush(rest, F, free, iterations, step, pin_border)(V)


class DeltaMush:
    """Delta Mush of the free vertices, set up once on the rest pose for any frame.

    As Blender's Corrective Smooth and Maya's Delta Mush deformer do it: the rest pose
    is smoothed (``iterations`` steps of uniform Laplacian smoothing, ``step`` of the
    way to the neighbours' mean, the fixed vertices held) and each free vertex's delta
    to the smoothed rest is stored in the smoothed surface's local frame (its vertex
    normal and the tangent toward its first neighbour). A frame is smoothed the same
    way and the deltas are added back in its own frames, so a rigid motion comes back
    exactly and the dent, which smoothing removes, does not return. Too few iterations
    leave part of the dent; more spread the correction. ``pin_border`` holds the free
    vertices on the open border of F (Blender's ``use_pin_boundary``, off by default as
    there): they no longer shrink along it, but a dent that runs to the border stays.
    """

    def __init__(self, rest: ArrayLike, F: Triangles, free: Mask, iterations: int = 20,
                 step: float = 0.5, pin_border: bool = False) -> None:
        rest = np.asarray(rest, dtype=np.float64)
        if pin_border:
            free = free & ~border_vertices(F, len(rest))
        A = adjacency(F, len(rest)).tocsr()
        self.F, self.free = F, free
        self.U = uniform_laplacian(A).tocsr()[free]
        self.iterations, self.step = int(iterations), float(step)
        self.neighbour = A.indices[A.indptr[:-1]]
        S = self._smooth(rest)
        self.delta = np.einsum("nij,nj->ni", self._frames(S), (rest - S)[free])

    def _smooth(self, V):
        X = np.array(V, dtype=np.float64)
        for _ in range(self.iterations):
            X[self.free] += self.step * (self.U @ X)
        return X

    def _frames(self, S):
        """(k, 3, 3) rows normal, tangent, bitangent at the free vertices of S."""
        N = vertex_normals(S, self.F)[self.free]
        T = (S[self.neighbour] - S)[self.free]
        T -= np.sum(T * N, axis=1, keepdims=True) * N
        T /= np.linalg.norm(T, axis=1, keepdims=True)
        return np.stack((N, T, np.cross(N, T)), axis=1)

    def __call__(self, V: ArrayLike) -> Points:
        """(n, 3): the frame ``V`` with its free vertices mushed."""
        S = self._smooth(V)
        S[self.free] += np.einsum("nij,ni->nj", self._frames(S), self.delta)
        return S
