"""Patch bases: the one home of palooza.subdiv's spline weights and changes of basis.

Cubic B-spline, Bezier (Bernstein) and power bases of one span with their derivatives,
the bicubic B-spline and Gregory patch weights, and the matrices between the bases, as
OpenSubdiv keeps them in ``far/patchBasis.h``. patches, evaluate, endcaps and queries
and the viewer's bounds use them; the viewer's GLSL keeps its own copy of the B-spline
weights, which tests/test_viewer_glsl_basis.py checks against this one.
"""

from __future__ import annotations

from math import comb

import numpy as np
from numpy.typing import ArrayLike, NDArray

Floats = NDArray[np.float64]

# (s order, t order) of the derivatives a patch evaluation returns, in order: P, dP/ds,
# dP/dt, d2P/ds2, d2P/dsdt, d2P/dt2 (OpenSubdiv's wP, wDs, wDt, wDss, wDst, wDtt).
DERIVATIVES = ((0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2))

# Bezier points of a uniform cubic B-spline span from its four control points, one axis:
# (c0 + 4 c1 + c2) / 6, (4 c1 + 2 c2) / 6, (2 c1 + 4 c2) / 6, (c1 + 4 c2 + c3) / 6.
BSPLINE_TO_BEZIER = np.array([[1, 4, 1, 0], [0, 4, 2, 0], [0, 2, 4, 0], [0, 1, 4, 1]]) / 6.0
BEZIER_TO_BSPLINE = np.linalg.inv(BSPLINE_TO_BEZIER)
# Power-basis coefficients of a span, P(t) = [1 t t^2 t^3] @ M @ p, from its B-spline
# control points (the uniform B-spline basis matrix) and from its Bezier points (the
# Bernstein polynomials, one per column).
BSPLINE_TO_POWER = np.array([[1, 4, 1, 0], [-3, 0, 3, 0], [3, -6, 3, 0], [-1, 3, -3, 1]]) / 6.0
BEZIER_TO_POWER = np.array([[1, 0, 0, 0], [-3, 3, 0, 0], [3, -6, 3, 0], [-1, 3, -3, 1]],
                           dtype=float)
POWER_TO_BEZIER = np.linalg.inv(BEZIER_TO_POWER)

# Slots (4 j + i of the bicubic Bezier net) of the Gregory points of corner k: the
# corner P, its edge points Ep (along the face's next edge) and Em (along its previous
# edge), and the interior point that Fp and Fm blend into.
GREGORY_BEZIER_SLOTS = ((0, 1, 4, 5), (3, 7, 2, 6), (15, 14, 11, 10), (12, 8, 13, 9))


def bspline_basis(t: ArrayLike, order: int = 1) -> tuple[Floats, ...]:
    """Uniform cubic B-spline weights at parameters ``t`` and their derivatives.

    The four blending functions of one span of a uniform cubic B-spline (de Boor 1978,
    "A Practical Guide to Splines"; OpenSubdiv ``EvalBasisBSpline``). t: (n,) in
    [0, 1]; order: highest derivative, 0 to 2. Returns ``(w, dw)`` for order 1, with
    ``d2w`` appended for order 2: each (n, 4), the weights of the span's control points
    and their derivatives with respect to ``t``.
    """
    t = np.asarray(t, dtype=float)
    s = 1.0 - t
    w = np.stack((s**3, 3 * t**3 - 6 * t**2 + 4, -3 * t**3 + 3 * t**2 + 3 * t + 1, t**3), -1) / 6
    dw = np.stack((-(s**2), 3 * t**2 - 4 * t, -3 * t**2 + 2 * t + 1, t**2), -1) / 2
    d2w = np.stack((s, 3 * t - 2, -3 * t + 1, t), -1) if order >= 2 else None
    return tuple(x for x in (w, dw, d2w)[: order + 1] if x is not None)


def bezier_basis(t: ArrayLike, order: int = 1) -> tuple[Floats, ...]:
    """Cubic Bernstein polynomials at parameters ``t`` and their derivatives.

    ``B_i(t) = C(3, i) t^i (1 - t)^(3 - i)`` (OpenSubdiv ``EvalBasisBezier``). t: (n,);
    order: highest derivative, 0 to 2. Returns ``(w, dw)`` for order 1, with ``d2w``
    appended for order 2: each (n, 4), the weights of a span's Bezier points.
    """
    t = np.asarray(t, dtype=float)
    u = 1.0 - t
    w = np.stack([u**3, 3 * t * u**2, 3 * t**2 * u, t**3], -1)
    dw = np.stack([-3 * u**2, 3 * u**2 - 6 * t * u, 6 * t * u - 3 * t**2, 3 * t**2], -1)
    d2w = np.stack([6 * u, 6 * t - 12 * u, 6 * u - 12 * t, 6 * t], -1) if order >= 2 else None
    return tuple(x for x in (w, dw, d2w)[: order + 1] if x is not None)


def power_basis(t: ArrayLike, order: int = 1) -> Floats:
    """(n, order + 1, 4): rows ``[1, t, t^2, t^3]`` and their derivatives up to ``order``
    (0 to 2), the row vector that multiplies a span's power-basis coefficients."""
    t = np.asarray(t, dtype=float)
    t2 = t * t
    out = np.zeros((len(t), order + 1, 4))
    out[:, 0, 0], out[:, 0, 1], out[:, 0, 2], out[:, 0, 3] = 1.0, t, t2, t2 * t
    if order >= 1:
        out[:, 1, 1], out[:, 1, 2], out[:, 1, 3] = 1.0, 2.0 * t, 3.0 * t2
    if order >= 2:
        out[:, 2, 2], out[:, 2, 3] = 2.0, 6.0 * t
    return out


def patch_weights(s: ArrayLike, t: ArrayLike, order: int = 1) -> tuple[Floats, ...]:
    """Weights of a bicubic B-spline patch's 16 control points at local (s, t).

    The tensor product of :func:`bspline_basis` in s and t (OpenSubdiv
    ``EvalBasisBSpline``), point ``4 j + i`` being the i-th along s and the j-th along
    t (``PatchTable.cvs`` order). s, t: (n,); order: highest derivative, 0 to 2.
    Returns (n, 16) weights of P, dP/ds and dP/dt for order 1, also of d2P/ds2,
    d2P/dsdt and d2P/dt2 for order 2 (the :data:`DERIVATIVES` order).
    """
    bs, bt = bspline_basis(s, order), bspline_basis(t, order)

    def outer(a: Floats, b: Floats) -> Floats:
        return (b[:, :, None] * a[:, None, :]).reshape(len(a), 16)

    count = (order + 1) * (order + 2) // 2
    return tuple(outer(bs[i], bt[j]) for i, j in DERIVATIVES[:count])


def gregory_weights(s: ArrayLike, t: ArrayLike) -> tuple[Floats, Floats, Floats]:
    """(n, 20) weights of P, dP/ds, dP/dt of a Gregory patch at local (s, t).

    Points per corner k (counter-clockwise from (0, 0)): P, Ep, Em, Fp, Fm. A bicubic
    Bezier patch whose interior point at each corner blends Fp and Fm rationally
    (Fp on the Ep edge, Fm on the Em edge): the Gregory patch of Loop, Schaefer, Ni and
    Castano 2009, "Approximating subdivision surfaces with Gregory patches for hardware
    tessellation", as OpenSubdiv's ``EvalBasisGregory``. Like OpenSubdiv, the
    derivatives hold the blend weights constant (they differ from the exact ones only
    inside the end caps, 2**-10 of a face wide at the reference level).
    """
    s, t = np.asarray(s, dtype=float), np.asarray(t, dtype=float)
    bs, dbs = bezier_basis(s)
    bt, dbt = bezier_basis(t)
    w, ws, wt = (np.zeros((len(s), 20)) for _ in range(3))
    # Fp is weighted by a and Fm by b: Fp alone on the corner's Ep edge, Fm on Em
    blend = [(s, t), (t, 1 - s), (1 - s, 1 - t), (1 - t, s)]
    for k in range(4):
        a, b = blend[k]
        total = a + b
        cp = np.where(total > 0, a / np.where(total > 0, total, 1.0), 0.5)
        for r, slot in enumerate(GREGORY_BEZIER_SLOTS[k]):
            i, j = slot % 4, slot // 4
            basis = (bs[:, i] * bt[:, j], dbs[:, i] * bt[:, j], bs[:, i] * dbt[:, j])
            for out, value in zip((w, ws, wt), basis, strict=True):
                if r < 3:
                    out[:, 5 * k + r] = value
                else:
                    out[:, 5 * k + 3], out[:, 5 * k + 4] = value * cp, value * (1 - cp)
    return w, ws, wt


def power_coefficients(points: Floats) -> Floats:
    """(n, 4, 4, 3) power-basis coefficients [patch, s power, t power, xyz] of bicubic
    B-spline patches from their (n, 16, 3) control points (row j of t, column i of s,
    point ``4 j + i``), as one matrix product over all patches."""
    points = points.reshape(-1, 16, 3)
    n = len(points)
    weights = np.einsum("ai,bj->abji", BSPLINE_TO_POWER, BSPLINE_TO_POWER).reshape(16, 16)
    coeffs = weights @ points.transpose(1, 0, 2).reshape(16, -1)  # [(a, b), (n, xyz)]
    return np.ascontiguousarray(coeffs.reshape(4, 4, n, 3).transpose(2, 0, 1, 3))


def evaluate_power(coeffs: Floats, s: ArrayLike, t: ArrayLike,
                   order: int = 1) -> tuple[Floats, ...]:
    """Patch positions and derivatives at (s, t) from power-basis coefficients:
    ``(P,)`` for order 0, ``(P, dP/ds, dP/dt)`` for 1, and also ``d2P/ds2, d2P/dsdt,
    d2P/dt2`` for 2: the power rows in s, then in t, as two batched matrix products.

    coeffs: (m, 4, 4, 3) from :func:`power_coefficients`; s, t: (m,), one per patch.
    """
    m = len(coeffs)
    X = (power_basis(s, order) @ coeffs.reshape(m, 4, 12)).reshape(m, order + 1, 4, 3)
    Y = power_basis(t, order)[:, None] @ X  # [patch, s derivative, t derivative, xyz]
    count = (order + 1) * (order + 2) // 2
    return tuple(Y[:, i, j] for i, j in DERIVATIVES[:count])


def power_to_bezier(x0: float, h: float) -> Floats:
    """(4, 4) map from a span's power coefficients to the Bezier points of its piece
    ``[x0, x0 + h]``: ``(x0 + h y)^a = sum_b C(a, b) x0^(a - b) h^b y^b`` re-expands
    the span in the piece's own parameter y, then :data:`POWER_TO_BEZIER`."""
    a, b = np.meshgrid(np.arange(4), np.arange(4), indexing="ij")
    binom = np.array([[1, 0, 0, 0], [1, 1, 0, 0], [1, 2, 1, 0], [1, 3, 3, 1]], float)
    shift = binom * np.where(a >= b, float(x0) ** np.maximum(a - b, 0), 0.0) * h**b
    return POWER_TO_BEZIER @ shift.T


def bernstein_product_weights(deg_a: int, deg_b: int) -> Floats:
    """w[k, a, b]: the product of two Bernstein polynomials in the Bernstein basis of
    the summed degree, ``B^deg_a_a B^deg_b_b = sum_k w[k, a, b] B^(deg_a + deg_b)_k``
    (Farin, "Curves and Surfaces for CAGD", the product of Bezier polynomials)."""
    w = np.zeros((deg_a + deg_b + 1, deg_a + 1, deg_b + 1))
    for a in range(deg_a + 1):
        for b in range(deg_b + 1):
            w[a + b, a, b] = comb(deg_a, a) * comb(deg_b, b) / comb(deg_a + deg_b, a + b)
    return w
