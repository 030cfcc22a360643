"""A fill that carries the surroundings' mean curvature across the region.

The biharmonic fill asks the Laplacian of the positions, the mean-curvature normal
-2 H n, to be harmonic, so it flattens what is curved: on a sphere the coordinates are
not biharmonic. Schneider & Kobbelt 2001 ("Geometric fairing of irregular meshes for
free-form surface design") split the mean-curvature normal into its scalar H and the
normal and ask only H to be smooth: spheres, cylinders and planes are then exact, and a
surface whose curvature varies slowly across the region (an ellipsoid's, a torus's)
nearly so. Here the scalar is fitted to the surroundings and the positions follow it
in the biharmonic fill's own least squares.
"""

import numpy as np
from numpy.typing import ArrayLike, NDArray

from palooza.dent.arrays import Mask, Points, Triangles
from palooza.dent.operators import vertex_normals
from palooza.dent.polyharmonic import PolyharmonicFill, fill_operators
from palooza.dent.quadric import quadratic_terms
from palooza.errors import PaloozaError
from palooza.polymesh import adjacency, rings

# Normal-direction updates per frame: each re-solves with the fill's latest normals.
_STEPS = 3
# Coefficients of a polynomial in three coordinates of degree 0, 1 and 2.
_TERMS = (1, 4, 10)
# The most the polynomial may leave unexplained of the curvature read around the region
# (RMS residual over RMS value) for the fill to apply: on irregular tessellations the
# cotangent Laplacian's pointwise mean curvature is noise (it does not converge
# pointwise; Hildebrandt et al. 2006, "On the convergence of metric and geometric
# properties of polyhedral surfaces"), and so is a fill that follows it. On the
# benchmark family regular grids, quads and mixed n-gons read 0 to 0.14, jittered and
# Delaunay meshes 0.25 to 1.
SMOOTHNESS = 0.15


class CurvatureBase:
    """The region filled so that its mean curvature continues the surroundings'.

    Built from the surface V, F and the mask ``free``: the biharmonic fill of V gives
    the surface the operators (cotangent L, mass M) are rebuilt on, since the dented
    input's would carry the dent's own curvature into the fill; K is the region and
    the ring next to it (the vertices whose Laplacian the region moves) and S the
    ``band`` rings beyond K, where the scalar h = n . M^-1 L X is read. Calling it with
    positions (any frame of the same mesh) fits h on S by a mass-weighted polynomial in
    the 3-D coordinates, evaluates it on K, and minimizes the biharmonic fill's energy
    sum_K |L X - M h n|^2 / M over the region, n the fill's normals, updated
    :data:`_STEPS` times (h clipped to the range read on S). The result equals V off
    the region, so it fits the interface of :data:`palooza.dent.fairing.BASES` as a
    base that fills the region itself (a candidate of order 0, with no fill of its
    offset). The polynomial's degree (0, 1 or 2) is the one that, fitted on
    the outer rings of S in V, best predicts h on its ring nearest the region: a
    constant where the curvature is (a sphere's, a cylinder's), which a quadratic
    would fit to noise and extrapolate. ``applies``: whether S holds enough vertices
    to fit a quadratic and, with ``fit``, whether the fit explains the curvature read
    on V to :data:`SMOOTHNESS` (and the region leaves enough fixed to fill it at all);
    without ``fit`` only the count is checked (a base asked whether it could apply to
    a region). ``fill``: the biharmonic fill of ``free`` on V, if one is factored
    already.
    """

    # Whether its fit needs rings beyond the region: applies can fail for want of them,
    # and validation asks it to win at two hole sizes only (see fairing._wins).
    needs_room = True
    # Whether it moves vertices along the surface as well as onto it (validation_scores).
    slides = True
    # Whether it fills the region itself, so that its offset around it is 0.
    fills_region = True

    def __init__(self, V: Points, F: Triangles, free: Mask, band: int, fit: bool = True,
                 fill: PolyharmonicFill | None = None) -> None:
        A = adjacency(F, len(V))
        around = rings(A, free, 1 + band)
        self.K = free | around[0]
        self.S = np.any(around[1:], axis=0)
        self.applies = int(around[1].sum()) >= 1 and int(self.S.sum()) >= 2 * _TERMS[-1]
        if not (self.applies and fit):
            return
        self.F, self.free = F, free
        try:
            X = (fill or PolyharmonicFill(V, F, free, 2))(V)
            L, inv_mass = fill_operators(X, F)
            self.fill = PolyharmonicFill(V, F, free, 2, (L, inv_mass))
        except PaloozaError:  # too little is fixed around the region to fill it
            self.applies = False
            return
        self.source = L[free][:, self.K]
        # h on S reads the Laplacian's rows of S, which reach one ring beyond it.
        self.rows = (L[self.S], inv_mass.diagonal()[self.S])
        self.weights = np.sqrt(1.0 / self.rows[1])
        self.origin = X[self.S].mean(axis=0)
        self.scale = float(np.ptp(X[self.S], axis=0).max()) or 1.0
        self.terms = self._degree(V, around[1][self.S])
        h, coefficients = self._fit(V)
        residual = self.weights * (self._terms(V[self.S]) @ coefficients - h)
        size = float(np.linalg.norm(self.weights * h))
        self.applies = size > 0.0 and float(np.linalg.norm(residual)) < SMOOTHNESS * size

    def _terms(self, P: Points) -> NDArray[np.float64]:
        return quadratic_terms((P - self.origin) / self.scale)[:, :self.terms]

    def _read(self, V: Points) -> NDArray[np.float64]:
        """h = n . M^-1 L V on S."""
        rows, inv_mass = self.rows
        return np.sum((rows @ V) * inv_mass[:, None] * vertex_normals(V, self.F)[self.S], axis=1)

    def _fit(self, V: Points) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """h on S read from V, and the coefficients of the polynomial fitted to it."""
        h = self._read(V)
        coefficients = np.linalg.lstsq(self._terms(V[self.S]) * self.weights[:, None],
                                       h * self.weights, rcond=None)[0]
        return h, coefficients

    def _degree(self, V: Points, inner: Mask) -> int:
        """The number of terms whose fit on S less its ``inner`` ring best predicts h there."""
        h, w = self._read(V), self.weights
        P = quadratic_terms((V[self.S] - self.origin) / self.scale)
        errors = []
        for count in _TERMS:
            c = np.linalg.lstsq(P[~inner, :count] * w[~inner, None], h[~inner] * w[~inner],
                                rcond=None)[0]
            errors.append(float(np.linalg.norm(w[inner] * (P[inner, :count] @ c - h[inner]))))
        # The fewest terms that predict as well up to rounding (a cylinder's constant).
        tie = min(errors) * (1.0 + 1e-6) + 1e-12 * float(np.linalg.norm(w[inner] * h[inner]))
        return next(count for count, error in zip(_TERMS, errors, strict=True) if error <= tie)

    def __call__(self, V: ArrayLike) -> Points:
        """(n, 3): ``V`` with the region filled to the surroundings' mean curvature."""
        V = np.asarray(V, dtype=np.float64)
        h, coefficients = self._fit(V)
        X = self.fill(V)
        plain = X[self.free]
        for _ in range(_STEPS):
            # Clipped to the range read: the polynomial is fitted, not trusted to extrapolate.
            hK = np.clip(self._terms(X[self.K]) @ coefficients, h.min(), h.max())
            target = hK[:, None] * vertex_normals(X, self.F)[self.K]
            X[self.free] = plain + self.fill.lu.solve(self.source @ target)
        return X
