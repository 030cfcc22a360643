"""Polyharmonic fairing of a dent region over fixed surroundings: palooza's default pull.

The region is filled with a bi- or triharmonic surface, either directly or as an offset
from a base fitted to the rim (a cubic height field; for a band around a limb, a lofted
generalized cylinder); rim validation picks it per connected region.
"""

import numpy as np
from scipy.sparse.csgraph import connected_components

from palooza.dent.loft import LoftBase
from palooza.dent.operators import vertex_normals
from palooza.dent.polyharmonic import PolyharmonicFill
from palooza.errors import PaloozaError
from palooza.polymesh import adjacency, rings


def polyharmonic_fill(V, F, free, order=None, iterations=1):
    """Replace the free vertices by the solution of (L M^-1)^(k-1) L X = 0, k = ``order``.

    The discrete k-harmonic surface over fixed surroundings (Botsch & Kobbelt 2004, "An
    intuitive framework for real-time freeform modeling"; Jacobson et al. 2010): with
    every vertex outside ``free`` fixed, the fill matches the first k rings around the
    region, which gives continuity of position (k = 1), tangent plane (k = 2) and
    curvature (k = 3). With k = 3 the surroundings' bending carries across the dent, so
    bent slopes stay bent; where the surface's curvature itself varies across the
    region, k = 2 can predict it better.

    order: k, 1 (membrane) to 4; None (the default) runs :class:`ValidatedFill`, which
    picks the order and the base per connected region by rim validation.
    iterations: how many times L (cotangent) and M (lumped mass) are built and the fill
    solved, each time from the previous result; 1 uses the dented input's operators.
    """
    X = V.copy()
    for _ in range(iterations):
        X = fill_operator(X, F, free, order)(X)
    return X


def fill_operator(V, F, free, order=None):
    """The fill of :func:`polyharmonic_fill` factored on V, F for any positions of the mesh:
    a :class:`ValidatedFill` (order None) or a :class:`PolyharmonicFill` of that order."""
    return ValidatedFill(V, F, free) if order is None else PolyharmonicFill(V, F, free, order)


def validated_fill(V, F, free, orders=(2, 3), band=3):
    """The fill, (base or None, order), that best predicts the region's undented rim.

    Candidates, for each k in ``orders``: the k-harmonic fill of the positions (Botsch &
    Kobbelt 2004), and the k-harmonic fill of their offset from a base surface fitted to
    the surroundings, one of :data:`BASES`: ``"cubic"``, the least-squares cubic height
    field of the surroundings (:class:`CubicBase`, an osculating jet fit as in Cazals &
    Pouget 2003, "Estimating differential quantities using polynomial fitting of
    osculating jets"), which takes the surface's varying curvature across the region
    (an ellipsoid's) from the whole rim rather than from the k rings a fill sees; and
    ``"loft"``, for a band around a limb, the generalized cylinder swept along the
    band's own centreline with the rims' cross-section
    (:class:`palooza.dent.loft.LoftBase`), which keeps the limb round where a fill
    shrinks it like a soap film. Leave-out validation: the region and the ``band`` rings
    around it (which are not dented) are filled from what lies beyond (the base fitted
    on the next ``band`` rings), and the candidate whose fill lands closest to the
    band's actual positions (RMS) wins. A base is a candidate only where it
    ``applies`` to both the region and the region with its rings: the cubic where the
    rings of both its fits are a height field over the fit's frame (not on a band
    around a limb, nor across most of a tube's girth), the loft where both are bands.
    """
    ring = np.any(rings(adjacency(F, len(V)), free, band), axis=0)
    test = free | ring
    offsets = {None: np.zeros_like(V)}
    for name, Base in BASES.items():
        base = Base(V, F, test, band)
        if base.applies and Base(V, F, free, band).applies:
            offsets[name] = V - base(V)
    errors = {}
    for k in orders:
        fill = PolyharmonicFill(V, F, test, k)
        for name, offset in offsets.items():
            X = (V - offset) + fill(offset) if name else fill(V)
            errors[name, k] = np.sqrt(np.mean(np.sum((X - V)[ring] ** 2, axis=1)))
    return min(errors, key=errors.get)


def region_parts(F, free):
    """Boolean masks of the connected parts of the region ``free`` (largest first)."""
    idx = np.flatnonzero(free)
    A = adjacency(F, len(free))[idx][:, idx]
    count, label = connected_components(A, directed=False)
    parts = []
    for k in np.argsort(-np.bincount(label, minlength=count), kind="stable"):
        mask = np.zeros(len(free), dtype=bool)
        mask[idx[label == k]] = True
        parts.append(mask)
    return parts


class ValidatedFill:
    """The default fill: per connected region, the candidate :func:`validated_fill` picks.

    Built once from the surface V, F and the mask ``free`` (validation, base frames and
    factorizations); calling it with positions of the same mesh (an animated frame)
    refits the bases and back-substitutes. Parts are filled one after another, each
    over the others as they are after their own fill.
    """

    def __init__(self, V, F, free, band=3):
        self.parts = []
        for part in region_parts(F, free):
            name, order = validated_fill(V, F, part, band=band)
            base = BASES[name](V, F, part, band) if name else None
            self.parts.append((part, base, PolyharmonicFill(V, F, part, order)))

    def __call__(self, V):
        """(n, 3) positions with every region part filled from the others in ``V``."""
        X = np.array(V, dtype=np.float64)
        for part, base, fill in self.parts:
            if base is None:
                X = fill(X)
            else:
                B = base(X)
                X[part] = (B + fill(X - B))[part]
        return X


class CubicBase:
    """Projection onto the cubic height field fitted to the rings around a region.

    The frame is the principal axes (PCA) of the ``band`` rings around ``free`` in V,
    fixed at construction; calling it with positions fits z = p(x, y), a polynomial of
    degree 3, to those rings by least squares in that frame and moves every vertex along
    the frame's z onto it, so V - base(V) is the height off the fit (0 on the rings
    wherever the surroundings are such a height field, e.g. a plane). ``applies``
    says whether the rings are a height field over the frame at all: every ring
    vertex normal on the same side of the frame's plane.
    """

    def __init__(self, V, F, free, band):
        self.ring = np.any(rings(adjacency(F, len(V)), free, band), axis=0)
        P = V[self.ring]
        if len(P) < 3:
            raise PaloozaError(f"the region leaves {len(P)} vertices around it: at least 3 "
                               "are needed to fit the surface it is pulled toward")
        self.origin = P.mean(axis=0)
        self.frame = np.linalg.svd(P - self.origin, full_matrices=False)[2]
        up = vertex_normals(V, F)[self.ring] @ self.frame[2]
        self.applies = bool(np.all(up > 0.0) or np.all(up < 0.0))

    def __call__(self, V):
        """(n, 3): ``V`` moved along the frame's z onto the cubic fitted to its rings."""
        Q = (np.asarray(V, dtype=np.float64) - self.origin) @ self.frame.T
        coefficients = np.linalg.lstsq(_cubic_terms(Q[self.ring]), Q[self.ring, 2],
                                       rcond=None)[0]
        Q[:, 2] = _cubic_terms(Q) @ coefficients
        return Q @ self.frame + self.origin


def _cubic_terms(Q):
    x, y = Q[:, 0], Q[:, 1]
    return np.stack([x ** i * y ** (d - i) for d in range(4) for i in range(d + 1)], axis=1)


# The bases a validated fill may fill the offset from, by name (see validated_fill).
BASES = {"cubic": CubicBase, "loft": LoftBase}
