"""A lofted base for a region that is a band around a limb: a generalized cylinder.

A band painted all the way around a limb (a skinning collapse at a joint) is swept by a
cross-section along a centreline, as a generalized cylinder (Binford 1971; Agin &
Binford 1976) or sweep surface: the centreline and the ring planes come from the band's
own low-frequency shape, which linear blend skinning gets nearly right (each ring is the
rest ring under (1 - w) I + w R, a scaled rotation in the bending plane), and the
cross-section from the undented rings just outside each rim, which skinning flattens
(by that scale) inside the band.
"""

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike
from scipy.sparse.csgraph import connected_components

from palooza.dent.arrays import Mask, Points, Triangles
from palooza.dent.polyharmonic import PolyharmonicFill
from palooza.polymesh import adjacency, border_vertices, rings

# Fourier harmonics of the cross-section's radius around the centreline.
_HARMONICS = 4
# Std of the centreline fit's Gaussian kernel, in units of a face's mean span in s.
_BANDWIDTH = 2.0
# Barycentric quadrature points of the centreline fit on each triangle.
_QUADRATURE = np.array([[4.0, 1.0, 1.0], [1.0, 4.0, 1.0], [1.0, 1.0, 4.0]]) / 6.0
# Rings beyond the rims that the coordinate and the centreline fit reach over, so neither
# the fit's one-sided ends nor the jagged loops where the coordinate is fixed lie on the
# rims the cross-section is measured on.
_REACH = 2


def annulus_sides(F: Triangles, free: Mask) -> Mask | None:
    """The two sides of a band ``free``: masks of the two components of what is fixed.

    Returns None unless the vertices outside ``free`` next to it fall into exactly two
    connected components (a band around a limb, whose rims are two loops), not one (a
    patch), and none of them is on an open border of F: a rim that reaches one is no
    loop, and the region no band but a strip from border to border (on seed 32's
    ellipsoid, open at its poles, a trough's region with the border vertices it takes
    cut its patch in two, and the loft across it ended 2.4 times the biharmonic fill's
    error). Components that do
    not touch ``free`` (the surroundings of another dent in the same mesh, cut out apart
    from this one) do not count.
    """
    A = adjacency(F, len(free))
    fixed = np.flatnonzero(~free)
    count, label = connected_components(A[fixed][:, fixed], directed=False)
    (rim,) = rings(A, free, 1)
    touching = np.unique(label[rim[fixed]])
    if len(touching) != 2 or (rim & border_vertices(F, len(free))).any():
        return None
    sides = np.zeros((2, len(free)), dtype=bool)
    for side, component in enumerate(touching):
        sides[side, fixed[label == component]] = True
    return sides


class LoftBase:
    """Projection of a band and its rims onto the generalized cylinder lofted over it.

    Built from the surface V, F and the mask ``free``: the coordinate s along the band
    (harmonic, 0 beyond one side and 1 beyond the other, over ``free`` and the
    ``band`` + 2 rings around it) and the weights of the centreline fit are fixed at
    construction; calling it with positions (any frame of the same mesh) fits, from
    those positions,

    1. the centreline c(s) and the ring-plane normal n(s) at knots along s, by local
       quadratic regression of the positions on s with co-area weights (arc-length ring
       centroids) and the least-variance direction of the residual (the ring's plane);
    2. a frame around the centreline, carried from knot to knot by minimal rotation,
       and in it the radius as a truncated Fourier series of the angle, fitted on each
       side's ``band`` rings (the rims) and blended between them by smoothstep in s;

    and moves each vertex of ``free`` and its rings onto that surface across the limb
    only: at its own height over its ring's plane and its own direction from the
    centre, to the cross-section's radius. So a ring flattened by skinning is made
    round again, centred where it was; the rims move only by the Fourier fit's residual.
    ``applies`` says whether ``free`` is a band at all (see :func:`annulus_sides`) with
    room around it for the fit's rings; with ``fit`` False only that is worked out.
    ``fill`` is there for the interface of :data:`palooza.dent.fairing.BASES` (the
    loft's own fill is harmonic, of the coordinate s).
    """

    # Its fit needs rings beyond the band: applies is False around a band too close to
    # the patch's edge for them, and validation asks it to win at two hole sizes only
    # (see fairing._wins).
    needs_room = True
    # Whether it moves vertices along the surface as well as onto it (validation_scores).
    slides = False
    # Whether it fills the region itself, so that its offset around it is 0.
    fills_region = False

    def __init__(self, V: Points, F: Triangles, free: Mask, band: int, fit: bool = True,
                 fill: PolyharmonicFill | None = None) -> None:
        sides = annulus_sides(F, free)
        self.applies = sides is not None
        if sides is None:
            return
        layers = rings(adjacency(F, len(V)), free, band + _REACH)
        self.domain = free | np.any(layers, axis=0)
        far = sides & ~self.domain
        self.applies = bool(far[0].any() and far[1].any())
        if not (self.applies and fit):
            return
        s = PolyharmonicFill(V, F, self.domain, 1)(far[1].astype(np.float64)[:, None])
        self.s = s = s[self.domain, 0]
        rim = np.any(layers[:band], axis=0)
        self.rims = (rim & sides[0])[self.domain], (rim & sides[1])[self.domain]
        faces = (np.cumsum(self.domain) - 1)[F[self.domain[F].all(axis=1)]]
        self.samples = _quadrature(faces, len(s))
        # Co-area weights: face area times |grad s| is the length of the level set of s
        # through the face per unit of s, so the fitted ring centroids are arc-length
        # centroids (vertex areas would pull them to the stretched outside of a bend).
        length = np.repeat(_level_set_length(V[self.domain], faces, s), len(_QUADRATURE))
        width = _BANDWIDTH * np.ptp(s[faces], axis=1).mean()
        knots = 2.0 * np.ptp(s) / width if width > 0.0 else np.inf
        # A coordinate s that barely changes across faces is no coordinate along a limb
        # (more knots than vertices): the band is no tube the loft can follow.
        self.applies = bool(np.isfinite(knots) and knots < len(s))
        if not self.applies:
            return
        self.knots = np.linspace(s.min(), s.max(), int(np.ceil(knots)) + 1)
        try:
            self.weights, self.moments, self.fit = _local_quadratic(
                self.samples @ s, length, self.knots, width)
        except np.linalg.LinAlgError:  # a knot whose samples lie at fewer than 3 s
            self.applies = False
            return
        self.blend = np.clip((s - s[self.rims[0]].mean())
                             / (s[self.rims[1]].mean() - s[self.rims[0]].mean()), 0.0, 1.0)

    def __call__(self, V: ArrayLike) -> Points:
        """(n, 3): ``V`` with the band and its rings moved onto the lofted surface."""
        X = np.array(V, dtype=np.float64)
        P = X[self.domain]
        centre, normal = self._centreline(P)
        c, n, e1 = _frames(self.knots, centre, normal, self.s)
        radial = P - c
        height = np.sum(radial * n, axis=1, keepdims=True)
        radial -= height * n
        radius = np.linalg.norm(radial, axis=1)
        angle = np.arctan2(np.sum(radial * np.cross(n, e1), axis=1), np.sum(radial * e1, axis=1))
        terms = _fourier_terms(angle)
        a, b = (np.linalg.lstsq(terms[rim], radius[rim], rcond=None)[0] for rim in self.rims)
        h = self.blend * self.blend * (3.0 - 2.0 * self.blend)
        target = (1.0 - h) * (terms @ a) + h * (terms @ b)
        scale = target / np.where(radius > 0.0, radius, 1.0)
        X[self.domain] = c + height * n + scale[:, None] * radial
        return X

    def _centreline(self, P):
        """Knot centres and unit ring-plane normals: the local quadratic fit of P on s
        and the least-variance direction of what it leaves (each ring's plane)."""
        Q = self.samples @ P
        mean = Q.mean(axis=0)
        Q -= mean
        k = len(self.knots)
        coefficients = (self.fit @ Q).reshape(3, k, 3).transpose(1, 0, 2)
        second = (self.weights @ (Q[:, :, None] * Q[:, None, :]).reshape(-1, 9)).reshape(k, 3, 3)
        # The weighted residual scatter of a least-squares fit: sum w q q^T - C^T M C.
        scatter = second - np.einsum("kia,kij,kjb->kab", coefficients, self.moments, coefficients)
        normal = np.linalg.eigh(scatter)[1][:, :, 0]
        normal *= np.sign(np.sum(normal * coefficients[:, 1], axis=1))[:, None]
        return coefficients[:, 0] + mean, normal


def _quadrature(faces, n):
    """Sparse (len(faces) * q, n) matrix: positions at each face's quadrature points."""
    q = len(_QUADRATURE)
    rows = np.repeat(np.arange(len(faces) * q), 3)
    cols = np.repeat(faces, q, axis=0).ravel()
    values = np.tile(_QUADRATURE.ravel(), len(faces))
    return sp.csr_matrix((values, (rows, cols)), shape=(len(faces) * q, n))


def _local_quadratic(s, weight, knots, width):
    """Kernel-weighted local quadratic regression on ``s`` at each knot (Gaussian kernel
    of std ``width``, cut at 4 widths), a linear smoother (Fan & Gijbels 1996).

    Returns the sparse (k, m) weights, the (k, 3, 3) moment matrices M and the sparse
    (3k, m) fit: row i * k + j gives coefficient i (value, slope, half curvature) at
    knot j as a combination of the m samples. Local quadratic rather than linear: a
    local linear fit cuts the corner of a bend by its curvature times width squared.
    """
    d = s[None, :] - knots[:, None]
    knot, sample = np.nonzero(np.abs(d) < 4.0 * width)
    d = d[knot, sample]
    w = weight[sample] * np.exp(-0.5 * (d / width) ** 2)
    k, m = len(knots), len(s)
    sums = [np.bincount(knot, w * d ** p, minlength=k) for p in range(5)]
    moments = np.stack([np.stack([sums[i + j] for j in range(3)], -1) for i in range(3)], -2)
    inverse = np.linalg.inv(moments)
    fit = [w * sum(inverse[knot, i, j] * d ** j for j in range(3)) for i in range(3)]
    fit = sp.csr_matrix((np.concatenate(fit), (np.concatenate([knot + i * k for i in range(3)]),
                                               np.tile(sample, 3))), shape=(3 * k, m))
    return sp.csr_matrix((w, (knot, sample)), shape=(k, m)), moments, fit


def _level_set_length(V, F, s):
    """(m,) area times |grad s| of each triangle, s linear over it."""
    e1, e2 = V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]
    ds1, ds2 = s[F[:, 1]] - s[F[:, 0]], s[F[:, 2]] - s[F[:, 0]]
    # 2 A grad s = N x (ds2 e1 - ds1 e2) for the unit normal N, so A |grad s| is half that.
    return 0.5 * np.linalg.norm(ds1[:, None] * e2 - ds2[:, None] * e1, axis=1)


def _frames(knots, centre, normal, s):
    """Centre, unit normal and unit first frame vector of the rings at each s.

    The frame vector is carried along the knots by minimal rotation (each one projected
    onto the next ring's plane, the projection method of rotation-minimizing frames,
    Wang et al. 2008) and interpolated linearly, like the centre and normal, between them.
    """
    e = np.cross(normal[0], np.eye(3)[np.argmin(np.abs(normal[0]))])
    carried = [e / np.linalg.norm(e)]
    for n in normal[1:]:
        e = carried[-1] - np.dot(carried[-1], n) * n
        carried.append(e / np.linalg.norm(e))
    j = np.clip(np.searchsorted(knots, s) - 1, 0, len(knots) - 2)
    t = ((s - knots[j]) / (knots[j + 1] - knots[j]))[:, None]
    c, n, e1 = ((1.0 - t) * v[j] + t * v[j + 1] for v in (centre, normal, np.array(carried)))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    e1 -= np.sum(e1 * n, axis=1, keepdims=True) * n
    return c, n, e1 / np.linalg.norm(e1, axis=1, keepdims=True)


def _fourier_terms(angle):
    """(len(angle), 2 * _HARMONICS + 1) terms 1, cos(m a), sin(m a) of the radius series."""
    m = np.arange(1, _HARMONICS + 1)
    return np.concatenate([np.ones((len(angle), 1)), np.cos(angle[:, None] * m),
                           np.sin(angle[:, None] * m)], axis=1)
