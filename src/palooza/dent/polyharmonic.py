"""The k-harmonic fill of a region over fixed surroundings, factored once for many frames."""

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike
from scipy.sparse.linalg import splu

from palooza.dent.arrays import Mask, Operators, Points, Triangles
from palooza.dent.operators import cotangent_laplacian, mass_matrix
from palooza.errors import PaloozaError


def fill_operators(V: Points, F: Triangles) -> Operators:
    """(L, M^-1): the cotangent Laplacian and the inverse mixed Voronoi mass of V, F (as
    libigl's ``igl.harmonic``: the fill of a region and a few rings is the whole mesh's)."""
    return (cotangent_laplacian(V, F).tocsr(),
            sp.diags(1.0 / mass_matrix(V, F, "voronoi").diagonal()))


class PolyharmonicFill:
    """A k-harmonic fill of one region, factored once and applied to any number of frames.

    Built from the surface V, F (its :func:`fill_operators`, or ``operators`` given
    already) and the boolean mask ``free``; calling it with new positions (an animated
    frame of the same mesh) solves only a back-substitution. The result is linear in
    the positions, so it moves exactly as smoothly as the surroundings do from frame to
    frame. (L M^-1)^(k-1) L is symmetric and definite on the free vertices where every
    part of them reaches fixed ones, so it is factored with a symmetric ordering and
    diagonal pivots; where it is singular the fill is undetermined, a PaloozaError.
    """

    def __init__(self, V: Points, F: Triangles, free: Mask, order: int,
                 operators: Operators | None = None) -> None:
        L, inv_mass = operators or fill_operators(V, F)
        Q = L
        for _ in range(order - 1):
            Q = L @ (inv_mass @ Q)
        rows = Q.tocsr()[free]
        self.free, self.fixed = free, ~free
        self.coupling = rows[:, self.fixed]
        try:
            self.lu = splu(rows[:, free].tocsc(), permc_spec="MMD_AT_PLUS_A",
                           diag_pivot_thresh=0.0, options={"SymmetricMode": True})
        except RuntimeError:  # SuperLU: "Factor is exactly singular"
            raise PaloozaError("the region leaves too little fixed around it to pull "
                               "from: the fill is undetermined") from None

    def __call__(self, V: ArrayLike) -> Points:
        """(n, 3) positions with the free vertices filled from the others in ``V``."""
        X = np.array(V, dtype=np.float64)
        X[self.free] = self.lu.solve(-(self.coupling @ X[self.fixed]))
        return X
