"""Polyharmonic fairing of a dent region over fixed surroundings: palooza's default pull.

Order 2 is the classical biharmonic (thin plate) fill, order 3 meets the surroundings
with continuous curvature; the default picks between them by validating on the rim.
"""

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from palooza.dent.operators import cotangent_laplacian, mass_matrix
from palooza.dent.topology import adjacency, rings


def polyharmonic_fill(V, F, free, order=None, iterations=1):
    """Replace the free vertices by the solution of (L M^-1)^(k-1) L X = 0, k = ``order``.

    The discrete k-harmonic surface over fixed surroundings (Botsch & Kobbelt 2004, "An
    intuitive framework for real-time freeform modeling"; Jacobson et al. 2010): with
    every vertex outside ``free`` fixed, the fill matches the first k rings around the
    region, which gives continuity of position (k = 1), tangent plane (k = 2) and
    curvature (k = 3). With k = 3 the surroundings' bending carries across the dent, so
    bent slopes stay bent; where the surface's curvature itself varies across the
    region, k = 2 can predict it better.

    order: k, 1 (membrane) to 4; None (the default) picks 2 or 3 for this region with
    :func:`validated_order`. iterations: how many times L (cotangent) and M (lumped
    mass) are built and the fill solved, each time from the previous result; 1 uses the
    dented input's operators.
    """
    if order is None:
        order = validated_order(V, F, free)
    X = V.copy()
    for _ in range(iterations):
        X = PolyharmonicFill(X, F, free, order)(X)
    return X


def validated_order(V, F, free, orders=(2, 3), band=3):
    """The fill order that best predicts the undented surroundings of the region.

    Leave-out validation: the region and the ``band`` rings around it (which are not
    dented) are filled from what lies beyond, and the order whose fill lands closest to
    the band's actual positions (RMS) wins. On the benchmark this ranks the orders as
    their errors on the dent itself do, in every case.
    """
    ring = np.any(rings(adjacency(F, len(V)), free, band), axis=0)
    test = free | ring
    errors = [np.sqrt(np.mean(np.sum((PolyharmonicFill(V, F, test, k)(V) - V)[ring] ** 2,
                                     axis=1))) for k in orders]
    return orders[int(np.argmin(errors))]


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
