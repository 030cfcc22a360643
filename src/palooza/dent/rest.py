"""The rest-pose mode of the default pull: the dent goes, the rest pose's detail stays.

In a rig the dent comes from deforming a rest (bind) pose that has none. Per connected
part of the region, the pose's deformation of the rest is split into an affine map
fitted on the undented rings around the part and a remainder; the remainder, smooth
where the pose is, is filled across the part by a k-harmonic fill on the rest surface.
"""

import numpy as np
from numpy.typing import ArrayLike

from palooza.dent.arrays import Mask, Points, Triangles
from palooza.dent.fairing import region_parts
from palooza.dent.polyharmonic import PolyharmonicFill
from palooza.polymesh import adjacency, rings

# How much better the triharmonic fill of the remainder must validate to replace the
# biharmonic one.
_MARGIN = 0.5


class RestFill:
    """Pull dents out of frames of a posed mesh, keeping the detail of its rest pose.

    Built from the rest positions ``rest`` (n, 3), the triangles F, the mask ``free``
    and a first posed frame V; calling it with a frame X returns, for each connected
    part of ``free``,

        A(rest) + fill(X - A(rest))

    where A is the polynomial map of the rest positions (affine, or quadratic with
    ``degree`` 2, the default) that best takes the rest to X on the ``band`` rings
    around the part (least squares) and fill the k-harmonic fill of the
    remainder over the rest surface, factored once (Botsch & Kobbelt 2004; on the
    displacement, as in Botsch & Sorkine 2008, "On linear variational surface
    deformation methods"). An affine pose of an undented region therefore comes back
    to rounding, and so does every wrinkle, crease and bulge of the rest; only the
    smooth remainder of the pose beyond the fitted map (small for a bend or twist over
    the part's size) is interpolated across the part. The order
    (2 or 3) is picked per part by leave-out validation on V, as in
    :func:`palooza.dent.fairing.validated_fill`, with the biharmonic fill as the safe
    candidate.
    """

    def __init__(self, rest: ArrayLike, F: Triangles, free: Mask, V: Points, band: int = 3,
                 degree: int = 2) -> None:
        rest = np.asarray(rest, dtype=np.float64)
        A = adjacency(F, len(rest))
        self.parts = []
        for part in region_parts(F, free):
            layers = rings(A, part, 2 * band)
            ring = np.any(layers[:band], axis=0)
            terms = _terms(rest, ring, degree)
            order = self._order(rest, F, part, ring, np.any(layers[band:], axis=0), V, terms)
            self.parts.append((part, ring, terms, PolyharmonicFill(rest, F, part, order)))

    def _order(self, rest, F, part, ring, beyond, V, terms):
        """Leave-out validation: fill the part and its rings from the rings beyond."""
        test = part | ring
        remainder = _remainder(V, terms, beyond)
        scores = {}
        for k in (2, 3):
            X = PolyharmonicFill(rest, F, test, k)(remainder)
            scores[k] = np.sqrt(np.mean(np.sum((X - remainder)[ring] ** 2, axis=1)))
        return 3 if np.isfinite(scores[3]) and scores[3] < _MARGIN * scores[2] else 2

    def __call__(self, V: ArrayLike) -> Points:
        """(n, 3) positions with every region part pulled, each over the others."""
        X = np.array(V, dtype=np.float64)
        for part, ring, terms, fill in self.parts:
            remainder = _remainder(X, terms, ring)
            X[part] = (X - remainder + fill(remainder))[part]
        return X


def _terms(rest, ring, degree):
    """(n, t) monomials of the rest positions up to ``degree`` (1 or 2), centred and
    scaled on the ring so the least-squares fit is well conditioned."""
    Q = rest - rest[ring].mean(axis=0)
    Q /= np.sqrt(np.mean(np.sum(Q[ring] ** 2, axis=1)))
    columns = [np.ones(len(Q)), *Q.T]
    if degree == 2:
        columns += [Q[:, i] * Q[:, j] for i in range(3) for j in range(i, 3)]
    return np.stack(columns, axis=1)


def _remainder(V, terms, fit):
    """V minus the polynomial map of the rest fitted to V on the mask ``fit``. Directions
    the fit cannot see (a flat ring has no z) get no weight, by the pseudo-inverse."""
    coefficients = np.linalg.lstsq(terms[fit], V[fit], rcond=1e-10)[0]
    return V - terms @ coefficients
