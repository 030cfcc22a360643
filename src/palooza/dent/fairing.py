"""Polyharmonic fairing of a dent region over fixed surroundings: palooza's default pull.

Order 2 is the classical biharmonic (thin plate) fill; order 3, the default, meets the
surroundings with continuous curvature and so carries their bending across the dent.
"""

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
    fixed = ~free
    for _ in range(iterations):
        L = cotangent_laplacian(X, F).tocsr()
        inv_mass = sp.diags(1.0 / mass_matrix(X, F).diagonal())
        Q = L
        for _ in range(order - 1):
            Q = L @ (inv_mass @ Q)
        Q = Q.tocsr()
        rows = Q[free]
        X[free] = splu(rows[:, free].tocsc()).solve(-(rows[:, fixed] @ X[fixed]))
    return X
