"""The patch representation shared by CPU evaluation, queries and the GPU viewer.

The limit surface is covered by regular bicubic B-spline patches. Their control
vertices are linear combinations of the mesh points (a sparse stencil matrix built
once from topology), so an animated mesh only re-applies the stencils each frame; the
viewer keeps the control vertices in a float texture and each patch is 16 indices plus
its place in the ptex face.
"""

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp


@dataclass(frozen=True)
class PatchTable:
    """Bicubic B-spline patches covering the limit surface (or an approximation of it).

    stencils: (n_cv, n_points) sparse matrix; control vertices = ``stencils @ points``.
    cvs: (n_patches, 16) int32 indices into the control vertices, row-major over the
        4x4 grid: ``cvs[p, 4 * j + i]`` is control vertex i along u and j along v.
    face: (n_patches,) int32 ptex face (OpenSubdiv ``Far::PtexIndices`` numbering).
    origin: (n_patches, 2) float64 ptex (u, v) of the patch's (s, t) = (0, 0) corner.
    size: (n_patches,) float64 side of the patch in ptex (u, v): ``2 ** -depth``.
    A ptex location (u, v) in patch p has local ``(s, t) = ((u, v) - origin[p]) / size[p]``
    and ``dP/du = dP/ds / size[p]``.
    """

    stencils: sp.csr_matrix
    cvs: np.ndarray
    face: np.ndarray
    origin: np.ndarray
    size: np.ndarray

    def __len__(self):
        return len(self.cvs)

    def control_vertices(self, points):
        """(n_cv, 3) control vertices for mesh ``points`` (n_points, 3)."""
        return self.stencils @ np.asarray(points, dtype=float)


def bspline_basis(t):
    """Uniform cubic B-spline weights and first derivatives at parameters ``t``.

    Returns ``(w, dw)``, each (len(t), 4): the weights of the four control vertices of
    a span at ``t`` in [0, 1] and their derivatives with respect to ``t``.
    """
    t = np.asarray(t, dtype=float)
    s = 1.0 - t
    w = np.stack((s**3, 3 * t**3 - 6 * t**2 + 4, -3 * t**3 + 3 * t**2 + 3 * t + 1, t**3), -1) / 6
    dw = np.stack((-(s**2), 3 * t**2 - 4 * t, -3 * t**2 + 2 * t + 1, t**2), -1) / 2
    return w, dw


def patch_weights(s, t):
    """(n, 16) weights of P, dP/ds and dP/dt at local (s, t), in the ``cvs`` order."""
    ws, dws = bspline_basis(s)
    wt, dwt = bspline_basis(t)

    def outer(a, b):
        return (b[:, :, None] * a[:, None, :]).reshape(len(a), 16)

    return outer(ws, wt), outer(dws, wt), outer(ws, dwt)
