"""Per-patch bounds the viewer culls and tessellates with, from bicubic B-spline CVs.

Bounding spheres (convex-hull property), cones of normals from the Bezier normal patch
and second-derivative bounds; all vectorised over patches, recomputed per ground frame.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from palooza.subdiv.basis import BSPLINE_TO_BEZIER, bernstein_product_weights


def patch_controls(cvs: NDArray[np.integer], control_vertices: ArrayLike
                   ) -> NDArray[np.float64]:
    """(n, 4, 4, 3) B-spline control points ``[patch, j (along t), i (along s)]``.

    cvs: (n, 16) PatchTable.cvs; control_vertices: (n_cv, 3) positions.
    """
    return np.asarray(control_vertices, dtype=float)[cvs].reshape(-1, 4, 4, 3)


def bounding_spheres(ctrl: NDArray[np.float64]) -> NDArray[np.float64]:
    """(n, 4) centre and radius of a sphere holding each patch (it lies in its CVs' hull)."""
    lo, hi = ctrl.min(axis=(1, 2)), ctrl.max(axis=(1, 2))
    centre = 0.5 * (lo + hi)
    radius = np.linalg.norm(ctrl - centre[:, None, None], axis=-1).max(axis=(1, 2))
    return np.concatenate([centre, radius[:, None]], axis=1)


def normal_cones(ctrl: NDArray[np.float64], normal_sign: float = 1.0) -> NDArray[np.float64]:
    """(n, 4) unit axis and half-angle (radians) of a cone holding every patch normal.

    The unnormalised normal dP/ds x dP/dt of a bicubic patch is a bidegree-(5, 5)
    polynomial whose Bezier control vectors (products of the hodographs' control
    vectors) contain it in their convex cone (Sederberg & Meyers 1988, "Loop detection
    in surface patch intersections"); the cone is centred on their mean direction.
    ctrl: (n, 4, 4, 3) from :func:`patch_controls`; normal_sign: -1 for left-handed
    meshes, whose front faces are the other side. A half-angle of pi means no cone.
    """
    b = np.einsum("jl,ik,plkc->pjic", BSPLINE_TO_BEZIER, BSPLINE_TO_BEZIER, ctrl, optimize=True)
    du = 3.0 * (b[:, :, 1:] - b[:, :, :-1])  # (n, 4 along t, 3 along s, 3): degree (2, 3)
    dv = 3.0 * (b[:, 1:] - b[:, :-1])  # (n, 3 along t, 4 along s, 3): degree (3, 2)
    cross = np.cross(du[:, :, :, None, None], dv[:, None, None])  # (n, j, i, j', i', 3)
    ws, wt = bernstein_product_weights(2, 3), bernstein_product_weights(3, 2)
    normals = np.einsum("kiI,ljJ,pjiJIc->plkc", ws, wt, cross, optimize=True)
    normals = normal_sign * normals.reshape(len(ctrl), -1, 3)
    length = np.linalg.norm(normals, axis=-1)
    scale = length.max(axis=1, keepdims=True)
    nonzero = length > 1e-12 * np.maximum(scale, 1e-300)
    unit = np.where(nonzero[..., None], normals / np.where(nonzero, length, 1.0)[..., None], 0.0)
    axis = unit.sum(axis=1)
    axis_len = np.linalg.norm(axis, axis=1)
    axis = axis / np.where(axis_len > 0, axis_len, 1.0)[:, None]
    cos = np.where(nonzero, np.einsum("pkc,pc->pk", unit, axis), 1.0).min(axis=1)
    half_angle = np.arccos(np.clip(cos, -1.0, 1.0))
    half_angle[(axis_len <= 1e-9) | (half_angle >= np.pi / 2)] = np.pi
    return np.concatenate([axis, half_angle[:, None]], axis=1)


def curvature_bounds(ctrl: NDArray[np.float64]) -> NDArray[np.float64]:
    """(n,) ``Mss + 2 Mst + Mtt``: bounds on each patch's second derivatives in (s, t).

    For a uniform B-spline the second derivatives are convex combinations of the
    control points' second differences, so their largest norms bound them; an n x n
    grid then deviates from the patch by at most this / (8 n^2) (Filip, Magedson &
    Markot 1986, "Surface algorithms using bounds on derivatives").
    """
    dss = ctrl[:, :, :-2] - 2.0 * ctrl[:, :, 1:-1] + ctrl[:, :, 2:]
    dtt = ctrl[:, :-2] - 2.0 * ctrl[:, 1:-1] + ctrl[:, 2:]
    dst = ctrl[:, 1:, 1:] - ctrl[:, 1:, :-1] - ctrl[:, :-1, 1:] + ctrl[:, :-1, :-1]

    def largest(d: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.linalg.norm(d, axis=-1).max(axis=(1, 2))

    return largest(dss) + 2.0 * largest(dst) + largest(dtt)
