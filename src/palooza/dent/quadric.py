"""An implicit quadric fitted to the surroundings, for the region to be moved back onto.

The fills and the cubic height field see the surface through its tessellation (the
fills through the cotangent Laplacian, whose curvature is noise on irregular meshes; the
height field through a frame that only a small cap keeps). An implicit quadric
f(p) = c . m(p), m the ten monomials of degree at most 2, is fitted to the points and
normals of the rings around the region alone: planes, spheres, cylinders, ellipsoids and
saddles are quadrics exactly, whatever their tessellation and however much of them the
region covers, and a smooth surface is one to second order (its osculating quadric).
The fit is the Hermite least squares of algebraic point set surfaces (Guennebaud &
Gross 2007, "Algebraic point set surfaces", there for spheres): f = 0 at the points,
the gradient's tangential part 0 and, with a small weight, its normal part 1 (f a
distance to first order).
"""

import numpy as np
from numpy.typing import ArrayLike, NDArray

from palooza.dent.arrays import Mask, Points, Triangles
from palooza.dent.operators import vertex_normals
from palooza.dent.polyharmonic import PolyharmonicFill
from palooza.errors import PaloozaError
from palooza.polymesh import adjacency, border_vertices, rings

# Weight of the normal part of the gradient: small, so it sets the scale of f (which the
# points and tangents leave free) and picks f = z over z(1 + b z) on a plane, but gives
# way to them where the gradient's length varies (an ellipsoid's f = p.A p - 1).
_SCALE_WEIGHT = 1e-2
# Ridge on the quadratic coefficients (in the rings' own scale): the tie-breaker on a
# plane, where z^2 and z x, z y vanish at every point.
_RIDGE = 1e-6
# Rings around the region that are projected too: the offsets the fills of order up to
# 3 read (and one to spare); vertices beyond keep their positions.
_REACH = 4


class QuadricBase:
    """Projection onto the implicit quadric fitted to the ``band`` rings around ``free``.

    Built from the surface V, F and the mask ``free``: the rings the fit reads, the
    faces their normals come from and the region's biharmonic fill are set up at
    construction; calling it with positions (any frame of the same mesh) fills the
    region, fits the quadric to the rings' points and vertex normals (see the module) in
    their principal frame scaled to their RMS radius, and moves the region and
    :data:`_REACH` rings around it onto f = 0 along the quadric's normals. Each
    vertex's normal u is the gradient's direction at its biharmonic fill (which lies
    near the surface), and the vertex moves along the line through it with direction u
    to the crossing nearest the fill (a root of a quadratic): a dent pressed in along
    the normals comes back to where it was pressed from, and no vertex lands on another
    sheet of the quadric (a plane's fit may be z (1 + b z) = 0, its second sheet a
    dent's depth away). A line that misses the quadric leaves its vertex at the fill,
    off the quadric by the fill's error. The rings' vertices on the mesh's open border
    are left out of the fit (their normals are one-sided). ``applies``: whether the
    rings hold enough vertices for the fit's ten coefficients; with ``fit``, also
    whether the region can be filled and the projection lands at finite positions.
    """

    # Whether its fit needs rings beyond the region (see fairing._wins).
    needs_room = False
    # Whether it moves vertices along the surface as well as onto it (validation_scores).
    slides = False
    # Whether it fills the region itself, so that its offset around it is 0.
    fills_region = False

    def __init__(self, V: Points, F: Triangles, free: Mask, band: int, fit: bool = True,
                 fill: PolyharmonicFill | None = None) -> None:
        self._kept: tuple[Points, Points] | None = None
        around = rings(adjacency(F, len(V)), free, max(band, _REACH))
        # Vertices on an open border are left out of the fit: their normals see the
        # faces on one side only.
        self.ring = np.any(around[:band], axis=0) & ~border_vertices(F, len(V))
        self.moved = free | np.any(around[:_REACH], axis=0)
        # The faces the rings' vertex normals come from.
        self.faces = F[np.any(self.ring[F], axis=1)]
        self.applies = int(self.ring.sum()) >= 10
        if not (self.applies and fit):
            return
        try:
            self.fill = fill or PolyharmonicFill(V, F, free, 2)
        except PaloozaError:  # too little is fixed around the region to fill it
            self.applies = False
            return
        self.applies = self._lands(V, free)

    def _lands(self, V: Points, free: Mask) -> bool:
        """Whether the projection of V lands at finite positions in ``free``."""
        return self._keep(V, self(V), free)

    def _keep(self, V: Points, X: Points, free: Mask) -> bool:
        """Whether X, the projection of the set-up frame V, is finite in ``free``; X is
        kept for a call with V again (the selection scores a base right after building
        it; the quadric's projections were a fifth of the default's set-up)."""
        self._kept = V.copy(), X
        return bool(np.isfinite(X[free]).all())

    def _kept_for(self, V: Points) -> Points | None:
        """A copy of the kept projection (:meth:`_keep`) where V is its frame, else None."""
        if self._kept is None or not np.array_equal(self._kept[0], V):
            return None
        return self._kept[1].copy()

    def __call__(self, V: ArrayLike) -> Points:
        """(n, 3): ``V`` with the region and its rings moved onto the fitted quadric."""
        V = np.array(V, dtype=np.float64)
        kept = self._kept_for(V)
        if kept is not None:
            return kept
        X = self.fill(V)
        P = X[self.ring]
        origin = P.mean(axis=0)
        # The rings' principal axes, so the fit does not depend on how the mesh is turned.
        axes = np.linalg.svd(P - origin, full_matrices=False)[2]
        scale = float(np.sqrt(np.mean(np.sum((P - origin) ** 2, axis=1)))) or 1.0
        N = vertex_normals(X, self.faces)[self.ring]
        A, b, c = _form(_fit((P - origin) @ axes.T / scale, N @ axes.T))
        Q0, Q = ((Y[self.moved] - origin) @ axes.T / scale for Y in (V, X))
        with np.errstate(divide="ignore", invalid="ignore"):
            V[self.moved] = origin + scale * _along_normals(Q0, Q, A, b, c) @ axes
        return V


def _rows(P: Points, R: Points) -> NDArray[np.float64]:
    """(n,) the dot products of the rows of P and R."""
    return np.einsum("ij,ij->i", P, R)


def _form(coefficients: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                                       float]:
    """The quadric of :func:`quadratic_terms` coefficients as f(q) = q.A q + b.q + c."""
    c0, bx, by, bz, xx, yy, zz, xy, yz, zx = coefficients
    A = np.array([[xx, xy / 2, zx / 2], [xy / 2, yy, yz / 2], [zx / 2, yz / 2, zz]])
    return A, np.array([bx, by, bz]), float(c0)


def _along_normals(Q0: Points, Q: Points, A: NDArray[np.float64], b: NDArray[np.float64],
                   c: float) -> Points:
    """Each point of Q0 moved onto the quadric q.A q + b.q + c = 0 along the quadric's
    normal u at the point's fill Q (near the quadric): to the root of the quadratic
    f(Q0 + t u) nearest Q's own place on that line (so on the sheet Q is near); to Q
    where the line misses the quadric."""
    u = 2.0 * Q @ A + b
    u /= np.sqrt(_rows(u, u))[:, None]
    # f(Q0 + t u) = a t^2 + beta t + f0.
    Q0A = Q0 @ A
    a = _rows(u @ A, u)
    beta = _rows(2.0 * Q0A + b, u)
    f0 = _rows(Q0A + b, Q0) + c
    fill = _rows(Q - Q0, u)
    # Both roots without cancellation (Numerical Recipes, section 5.6): q / a and f0 / q.
    q = -0.5 * (beta + np.copysign(np.sqrt(beta * beta - 4 * a * f0), beta))
    near, far = f0 / q, q / a
    t = np.where(np.abs(far - fill) < np.abs(near - fill), far, near)
    t = np.where(np.isfinite(t), t, fill)
    return Q0 + t[:, None] * u


def _fit(Q: Points, N: Points) -> NDArray[np.float64]:
    """(10,) coefficients of the quadric through the points Q with normals N (see module)."""
    terms, gradients = quadratic_terms(Q), _gradients(Q)  # (n, 10), (n, 3, 10)
    tangential = gradients - N[:, :, None] * np.einsum("nj,njk->nk", N, gradients)[:, None, :]
    along = np.einsum("nj,njk->nk", N, gradients)
    weight = np.sqrt(_SCALE_WEIGHT)
    ridge = np.zeros((6, 10))
    ridge[:, 4:] = np.sqrt(_RIDGE * len(Q)) * np.eye(6)
    A = np.concatenate((terms, tangential.reshape(-1, 10), weight * along, ridge))
    b = np.concatenate((np.zeros(len(Q) * 4), np.full(len(Q), weight), np.zeros(6)))
    return np.linalg.lstsq(A, b, rcond=None)[0]


def quadratic_terms(P: Points) -> NDArray[np.float64]:
    """(n, 10) monomials of degree at most 2 in the coordinates of P."""
    x, y, z = P.T
    return np.stack((np.ones_like(x), x, y, z, x * x, y * y, z * z, x * y, y * z, z * x), axis=1)


def _gradients(P: Points) -> NDArray[np.float64]:
    """(n, 3, 10) gradients of :func:`quadratic_terms` at the points P."""
    x, y, z = P.T
    G = np.zeros((len(P), 3, 10))
    G[:, 0, 1] = G[:, 1, 2] = G[:, 2, 3] = 1.0
    G[:, 0, 4], G[:, 1, 5], G[:, 2, 6] = 2.0 * x, 2.0 * y, 2.0 * z
    G[:, 0, 7], G[:, 1, 7] = y, x  # xy
    G[:, 1, 8], G[:, 2, 8] = z, y  # yz
    G[:, 2, 9], G[:, 0, 9] = x, z  # zx
    return G
