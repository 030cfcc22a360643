"""Polyharmonic fairing of a dent region over fixed surroundings: palooza's default pull.

Order 2 is the classical biharmonic (thin plate) fill; order 3, the default, meets the
surroundings with continuous curvature and so carries their bending across the dent.
"""

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from palooza.dent.operators import cotangent_laplacian, mass_matrix


def polyharmonic_fill(V, F, free, order=3, iterations=1):
    """Replace the free vertices by the solution of (L M^-1)^(k-1) L X = 0, k = ``order``.

    The discrete k-harmonic surface over fixed surroundings (Botsch & Kobbelt 2004, "An
    intuitive framework for real-time freeform modeling"; Jacobson et al. 2010): with
    every vertex outside ``free`` fixed, the fill matches the first k rings around the
    region, which gives continuity of position (k = 1), tangent plane (k = 2) and
    curvature (k = 3). Filling the coordinates with k = 3 reproduces the surroundings'
    curvature across the dent instead of flattening it, so bent slopes stay bent.

    order: k, 1 (membrane) to 4; higher orders see further out and are stiffer.
    iterations: how many times L (cotangent) and M (lumped mass) are built and the fill
    solved, each time from the previous result; 1 (the default, best on the benchmark)
    uses the dented input's operators.
    """
    X = V.copy()
    for _ in range(iterations):
        X = PolyharmonicFill(X, F, free, order)(X)
    return X


class PolyharmonicFill:
    """A k-harmonic fill of one region, factored once and applied to any number of frames.

    Built from the surface V, F (its cotangent L and lumped M) and the boolean mask
    ``free``; calling it with new positions (an animated frame of the same mesh) solves
    only a back-substitution. The result is linear in the positions, so it moves exactly
    as smoothly as the surroundings do from frame to frame.
    """

    def __init__(self, V, F, free, order=3):
        L = cotangent_laplacian(V, F).tocsr()
        inv_mass = sp.diags(1.0 / mass_matrix(V, F).diagonal())
        Q = L
        for _ in range(order - 1):
            Q = L @ (inv_mass @ Q)
        rows = Q.tocsr()[free]
        self.free, self.fixed = free, ~free
        self.coupling = rows[:, self.fixed]
        self.lu = splu(rows[:, free].tocsc())

    def __call__(self, V):
        """(n, 3) positions with the free vertices filled from the others in ``V``."""
        X = np.array(V, dtype=np.float64)
        X[self.free] = self.lu.solve(-(self.coupling @ X[self.fixed]))
        return X
