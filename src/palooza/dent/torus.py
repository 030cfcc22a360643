"""A torus fitted to the surroundings, for a region on a bent tube to be moved back onto.

A limb bent at a joint is a tube around a circular arc there, a torus: a quartic, which
the quadric base cannot follow across a region that spans much of the bend, and which
the fills flatten. The torus (centre c, axis a, major radius R, minor radius r) is
fitted to the points of the rings around the region, by Levenberg-Marquardt on their
geometric distances over all seven parameters, from two starts: the axis that the
rings' normal lines meet (the normals of a surface of revolution form a linear line
complex of pitch 0: Pottmann & Randrup 1998, "Rotational and helical surface
approximation for reverse engineering"), and the best of the axes of the surfaces of
revolution that osculate the points' paraboloid (from the points alone, as irregular
meshes make the normals noisy); each with its meridian circle, in the plane through
the axis, by Kasa's algebraic circle fit (Kasa 1976). Spheres (R = 0) are tori too.
"""

from typing import TypeAlias

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import least_squares

from palooza.dent.arrays import Mask, Points, Triangles
from palooza.dent.operators import vertex_normals
from palooza.dent.polyharmonic import PolyharmonicFill
from palooza.dent.quadric import QuadricBase

# Fits whose radii exceed this many times the rings' RMS radius are no torus: the rings
# are a cylinder or a plane (which the quadric fits exactly), and the torus fitted to
# them is a far circle's sliver.
_LARGEST = 1000.0
# A torus: (centre, unit axis, major radius R, minor radius r).
Torus: TypeAlias = tuple[Points, Points, float, float]
# k tori: centres and axes (k, 3) or (k, 1, 3), radii (k,) or (k, 1).
Tori: TypeAlias = tuple[Points, Points, NDArray[np.float64], NDArray[np.float64]]
# TorusBase._fit's result: (X, origin, scale, rings, torus or None).
_Fitted: TypeAlias = tuple[Points, Points, float, Points, Torus | None]
# Levenberg-Marquardt's budget of function evaluations (7 parameters).
_EVALUATIONS = 200


class TorusBase(QuadricBase):
    """Projection onto the torus fitted to the ``band`` rings around ``free``.

    The rings, the faces their normals come from, the moved vertices and the region's
    biharmonic fill are the quadric base's (:class:`palooza.dent.quadric.QuadricBase`,
    whose construction and interface it shares). At construction the torus is fitted
    (see the module) to the rings' points in their own frame and scale; calling it with
    positions (any frame of the same mesh) refits it from that fit, turned with the
    rings (their best rotation, Kabsch 1976), and from scratch only where that finds
    no torus: a frame's result depends on the set-up frame and its own, not on the
    frames between. It moves the region and the rings around it to their nearest
    points on the torus (in closed form): a dent pressed in along the normals, less
    deep than the tube's radius, comes back to where it was pressed from. A point on
    the torus's axis or core circle, which has no nearest point, stays at the region's
    fill, and so does the region on a frame where no torus fits. ``applies``: as the
    quadric's, and whether a torus fits at all (radii within :data:`_LARGEST` times
    the rings' size).
    """

    def __init__(self, V: Points, F: Triangles, free: Mask, band: int, fit: bool = True,
                 fill: PolyharmonicFill | None = None) -> None:
        # The set-up frame's rings (in their frame) and torus, every frame's start.
        self._setup: tuple[Points, Torus] | None = None
        super().__init__(V, F, free, band, fit, fill)

    def __call__(self, V: ArrayLike) -> Points:
        """(n, 3): ``V`` with the region and its rings moved onto the fitted torus (on a
        frame where no torus fits, the region filled, as the safe fill does)."""
        return self._project(V, self._fit(V))

    def _lands(self, V: Points, free: Mask) -> bool:
        """Whether a torus fits the rings of the set-up frame V and the region lands at
        finite positions; the fit is kept as every frame's start."""
        fitted = self._fit(V)
        if fitted[4] is None:
            return False
        self._setup = fitted[3], fitted[4]
        return bool(np.isfinite(self._project(V, fitted)[free]).all())

    def _project(self, V: ArrayLike, fitted: _Fitted) -> Points:
        """:meth:`__call__` of V, given :meth:`_fit` of it."""
        X, origin, scale, _, torus = fitted
        if torus is None:
            return X
        V = np.array(V, dtype=np.float64)
        Q = nearest_on_torus((V[self.moved] - origin) / scale, *torus)
        V[self.moved] = np.where(np.isfinite(Q), origin + scale * Q, X[self.moved])
        return V

    def _fit(self, V: ArrayLike) -> _Fitted:
        """The region's fill X of V, the rings' centroid and RMS radius, the rings in
        that frame, and the torus fitted to them there (None if none fits)."""
        X = self.fill(np.asarray(V, dtype=np.float64))
        P = X[self.ring]
        origin = P.mean(axis=0)
        scale = float(np.sqrt(np.mean(np.sum((P - origin) ** 2, axis=1)))) or 1.0
        P = (P - origin) / scale
        torus = None
        if self._setup is not None:
            rings, (centre, axis, R, r) = self._setup
            turn = _rotation(rings, P)
            torus = _refine(P, turn @ centre, turn @ axis, R, r)
        if torus is None:
            torus = fit_torus(P, vertex_normals(X, self.faces)[self.ring])
        return X, origin, scale, P, torus


def _rotation(P: Points, Q: Points) -> NDArray[np.float64]:
    """The rotation T that best takes the centred points P to Q (Q ~ P T^T; Kabsch
    1976, the SVD of P^T Q with its reflection removed)."""
    U, _, Wt = np.linalg.svd(P.T @ Q)
    flip = np.sign(np.linalg.det(Wt.T @ U.T)) or 1.0
    return Wt.T @ np.diag([1.0, 1.0, flip]) @ U.T


def fit_torus(P: Points, N: Points) -> Torus | None:
    """(centre, unit axis, R, r) of the torus nearest the points P (in the least-squares
    sense of their geometric distances): the better of two Levenberg-Marquardt fits
    (MINPACK, analytic Jacobian), one from the axis that the normal lines N meet and one
    from the nearest start from the points' curvature (:func:`_starts`); None where no
    start or no fit is a torus (see the module and :data:`_LARGEST`).

    Both are needed: where the normals are noisy the first starts far off, and on a
    small patch of a thin tube the second, from second order, fits the osculating
    surface as well as the torus and stops in a local minimum (0.003 to the first's
    1e-28, from a start 36 times nearer the points)."""
    normals, curvature = _starts(P, N)
    tried = [normals] if normals is not None else []
    if curvature is not None:
        costs = np.sum(torus_distances(P, *curvature) ** 2, axis=1)
        tried.append(tuple(x[int(np.argmin(costs)), 0] for x in curvature))
    tori = [t for t in (_refine(P, *start) for start in tried) if t is not None]
    return min(tori, key=lambda t: float(np.sum(torus_distances(P, *t) ** 2)), default=None)


def _refine(P: Points, centre: Points, axis: Points, R: float, r: float) -> Torus | None:
    """The Levenberg-Marquardt fit of the torus to the points P from the given one, over
    its centre, two tilts of its axis and its radii; None if it leaves the tori."""
    e = np.linalg.svd(axis[None, :])[2][1:]  # two directions across the start's axis

    def unpack(x: NDArray[np.float64]) -> tuple[Points, Points, Points]:
        """(centre, unit axis, unnormalized axis) at the parameters x."""
        a = axis + x[3:5] @ e
        return centre + x[:3], a / np.linalg.norm(a), a

    def jacobian(x: NDArray[np.float64]) -> NDArray[np.float64]:
        c, a, v = unpack(x)
        height, radial, out = _meridian(P, c, a, x[5])
        s = np.hypot(out, height)[:, None]
        normal = (out[:, None] * radial + height[:, None] * a) / s
        # d s / d a = h (q - out e) / s; the tilt moves a by (I - a a^T) e_k / |v|.
        tilt = ((e - np.outer(e @ a, a)) / np.linalg.norm(v)).T
        along_a = height[:, None] * ((P - c) - out[:, None] * radial) / s
        return np.c_[-normal, along_a @ tilt, -out[:, None] / s, np.full(len(P), -np.sign(x[6]))]

    result = least_squares(lambda x: torus_distances(P, *unpack(x)[:2], x[5], x[6]),
                           np.r_[0.0, 0.0, 0.0, 0.0, 0.0, R, r], jac=jacobian,
                           method="lm", max_nfev=_EVALUATIONS)
    c, a, _ = unpack(result.x)
    major, minor = float(result.x[5]), abs(float(result.x[6]))
    if not (np.isfinite(result.x).all() and max(abs(major), minor) < _LARGEST):
        return None
    return c, a, major, minor


def _starts(P: Points, N: Points) -> tuple[Torus | None, Tori | None]:
    """Starts of the fit, each the axis with the points' meridian circle about it
    (:func:`_meridian_circles`): the torus of the axis the normal lines meet
    (:func:`_normals_axis`, exact where the normals are), and the tori of the points'
    osculating paraboloid (:func:`_curvature_axes`, from the points alone) as arrays
    (k, 1, 3), (k, 1, 3), (k, 1), (k, 1): those that are tori, each None if none is."""
    on_axis, axes = _curvature_axes(P)
    point, axis = _normals_axis(P, N)
    centre, axis, R, r = _meridian_circles(P, np.r_[point[None], on_axis],
                                           np.r_[axis[None], axes])
    keep = (np.isfinite(centre).all(axis=1) & np.isfinite(axis).all(axis=1)
            & (np.maximum(np.abs(R), r) < _LARGEST))
    normals = (centre[0], axis[0], float(R[0]), float(r[0])) if keep[0] else None
    keep[0] = False
    curvature = (centre[keep, None], axis[keep, None], R[keep, None], r[keep, None]) \
        if keep.any() else None
    return normals, curvature


def _normals_axis(P: Points, N: Points) -> tuple[Points, Points]:
    """(a point on it, its direction): the axis that the normal lines (P, N) meet best
    (Pottmann & Randrup 1998: a.(p x n) + a_bar.n = 0 for the axis's Plücker
    coordinates (a, a_bar), a the smallest eigenvector of the 3 x 3 Schur complement
    once a_bar is solved out)."""
    M = np.cross(P, N)
    Mnn_inv = np.linalg.pinv(N.T @ N)
    S = M.T @ M - (M.T @ N) @ Mnn_inv @ (N.T @ M)
    axis = np.linalg.eigh(S)[1][:, 0]
    moment = -Mnn_inv @ (N.T @ M) @ axis
    moment -= (moment @ axis) * axis  # pitch 0: a rotation, no screw
    return np.cross(axis, moment), axis


def _curvature_axes(P: Points, tilts: int = 12) -> tuple[Points, Points]:
    """(points on them, directions), (k, 3) each: the axes of the surfaces of revolution
    that osculate the paraboloid fitted (least squares) to the points over their
    principal plane, at the point over the points' centroid. Each lies in the plane of
    the normal and one principal direction (the meridian's) and passes through the
    point where the normal line meets it, at the other principal curvature's radius
    (Meusnier: the parallel's normal curvature); its tilt in that plane, which second
    order leaves free, at ``tilts`` angles, both directions taken as the meridian's."""
    origin = P.mean(axis=0)
    frame = np.linalg.svd(P - origin, full_matrices=False)[2]
    x, y, z = ((P - origin) @ frame.T).T
    a, b, c, d, e, f = np.linalg.lstsq(np.c_[x * x, x * y, y * y, x, y, np.ones_like(x)], z,
                                       rcond=None)[0]
    normal = frame[2] - d * frame[0] - e * frame[1]
    normal /= np.linalg.norm(normal)
    curvatures, directions = np.linalg.eigh(np.array([[2 * a, b], [b, 2 * c]]))
    tilt = np.linspace(0.0, np.pi, tilts, endpoint=False)[:, None]
    points, axes = [], []
    for k in range(2):
        parallel = curvatures[1 - k]
        if abs(parallel) * _LARGEST < 1.0:
            continue  # the axis at infinity: a cylinder's, the quadric's
        meridian = directions[:, k] @ frame[:2]
        points.append(np.tile(origin + f * frame[2] + normal / parallel, (tilts, 1)))
        axes.append(np.cos(tilt) * meridian + np.sin(tilt) * normal)
    return np.reshape(points, (-1, 3)), np.reshape(axes, (-1, 3))


def _meridian_circles(P: Points, on_axis: Points, axis: Points) -> Tori:
    """Arrays (k, 3), (k, 3), (k,), (k,): the tori about the k axes (through the points
    ``on_axis``) whose meridian circles are Kasa's algebraic fits (Kasa 1976) to the
    points P in the meridian plane (NaN where a fit is no circle)."""
    height, _, radial = _meridian(P, on_axis[:, None], axis[:, None], 0.0)
    terms = np.stack((radial, height, np.ones_like(height)), axis=-1)  # (k, n, 3)
    rhs = -np.einsum("kni,kn->ki", terms, radial ** 2 + height ** 2)
    # pinv: an axis through the points (a plane's normal line) leaves the system singular.
    D, E, G = (np.linalg.pinv(np.einsum("kni,knj->kij", terms, terms)) @ rhs[..., None])[..., 0].T
    R, z0 = -D / 2, -E / 2
    with np.errstate(invalid="ignore"):
        r = np.sqrt(R * R + z0 * z0 - G)
    return on_axis + z0[:, None] * axis, axis, R, r


def _meridian(P: Points, centre: Points, axis: Points, R: float | NDArray[np.float64]
              ) -> tuple[NDArray[np.float64], Points, NDArray[np.float64]]:
    """Each point's height along the axis, unit radial direction, and radial distance
    less R: its place in the meridian plane relative to the core circle (over the
    leading axes of centre and axis, (k, 1, 3) for k tori, R (k, 1))."""
    height = np.sum((P - centre) * axis, axis=-1)
    radial = P - centre - height[..., None] * axis
    rho = np.linalg.norm(radial, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        return height, radial / rho[..., None], rho - R


def torus_distances(P: Points, centre: Points, axis: Points, R: float | NDArray[np.float64],
                    r: float | NDArray[np.float64]) -> NDArray[np.float64]:
    """(n,) signed distances of the points P from the torus (outside positive); (k, n)
    from k tori (see :func:`_meridian`)."""
    height, _, out = _meridian(P, centre, axis, R)
    return np.hypot(out, height) - np.abs(r)


def nearest_on_torus(P: Points, centre: Points, axis: Points, R: float, r: float) -> Points:
    """(n, 3) the nearest point on the torus to each point of P: on its meridian circle,
    along the line from the circle's centre (not finite on the axis or the core circle)."""
    height, radial, out = _meridian(P, centre, axis, R)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = abs(r) / np.hypot(out, height)
    return centre + radial * (R + t * out)[:, None] + (t * height)[:, None] * axis
