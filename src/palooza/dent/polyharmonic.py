"""The k-harmonic fill of a region over fixed surroundings, factored once for many frames."""

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from palooza.dent.operators import cotangent_laplacian, mass_matrix


class PolyharmonicFill:
    """A k-harmonic fill of one region, factored once and applied to any number of frames.

    Built from the surface V, F (its cotangent L and lumped M) and the boolean mask
    ``free``; calling it with new positions (an animated frame of the same mesh) solves
    only a back-substitution. The result is linear in the positions, so it moves exactly
    as smoothly as the surroundings do from frame to frame.
    """

    def __init__(self, V, F, free, order):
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
