"""Locating ptex (face, u, v) in the patches and batched limit-surface evaluation.

``locate`` plays OpenSubdiv's ``Far::PatchMap``; :class:`Evaluator` precomputes
everything that depends only on topology and locations, so a new frame of points
costs one sparse stencil product and, for grids of locations, three dense GEMMs.
"""

import numpy as np

from palooza.errors import PaloozaError
from palooza.subdiv.patches import patch_weights

_BITS = 15  # quadtree depth and cell index limits of the location keys


def _keys(face, depth, iu, iv):
    return (face.astype(np.int64) << (2 * _BITS + 4)) | (depth.astype(np.int64) << 2 * _BITS) \
        | (iu.astype(np.int64) << _BITS) | iv.astype(np.int64)


def locate(table, face, u, v):
    """Patch holding each ptex location and the local (s, t) there.

    table: :class:`~palooza.subdiv.patches.PatchTable`; face, u, v: (N,) ptex faces
    and parameters in [0, 1]. Returns ``(patch, s, t)``; raises :class:`PaloozaError`
    for a location outside every patch (bad face index, hole, u or v out of range).
    """
    face = np.asarray(face, dtype=np.int64).ravel()
    u = np.asarray(u, dtype=float).ravel()
    v = np.asarray(v, dtype=float).ravel()
    if not (len(face) == len(u) == len(v)):
        raise PaloozaError(f"face, u and v differ in length ({len(face)}, {len(u)}, {len(v)})")
    outside = ~((u >= 0) & (u <= 1) & (v >= 0) & (v <= 1))
    if np.any(outside):
        i = int(np.flatnonzero(outside)[0])
        raise PaloozaError(f"location {i}: (u, v) = ({u[i]}, {v[i]}) is outside [0, 1]")
    depth = np.rint(-np.log2(table.size)).astype(np.int64)
    cell = np.rint(table.origin / table.size[:, None]).astype(np.int64)
    keys = _keys(table.face, depth, cell[:, 0], cell[:, 1])
    order = np.argsort(keys)
    sorted_keys = keys[order]
    patch = np.full(len(face), -1, dtype=np.int64)
    for d in np.unique(depth):
        n = 1 << int(d)
        iu = np.minimum((u * n).astype(np.int64), n - 1)
        iv = np.minimum((v * n).astype(np.int64), n - 1)
        k = _keys(face, np.full_like(face, d), iu, iv)
        pos = np.minimum(np.searchsorted(sorted_keys, k), len(keys) - 1)
        hit = (sorted_keys[pos] == k) & (patch < 0)
        patch[hit] = order[pos[hit]]
    if np.any(patch < 0):
        i = int(np.flatnonzero(patch < 0)[0])
        raise PaloozaError(
            f"location {i}: ptex face {face[i]} has no limit surface there (a hole, a "
            "boundary face with interpolateBoundary none, or no such face)"
        )
    s = (u - table.origin[patch, 0]) / table.size[patch]
    t = (v - table.origin[patch, 1]) / table.size[patch]
    return patch, s, t


def evaluate_patches(table, cv, patch, s, t):
    """P, dP/du, dP/dv (each (N, 3)) at local (s, t) of ``patch`` for control vertices
    ``cv`` (n_cv, 3); derivatives are with respect to ptex (u, v)."""
    out = []
    for w in patch_weights(s, t):
        out.append(np.einsum("nk,nkx->nx", w, cv[table.cvs[patch]]))
    scale = 1.0 / table.size[patch][:, None]
    return out[0], out[1] * scale, out[2] * scale


class Evaluator:
    """Limit-surface evaluation at fixed ptex locations for any control-point positions.

    Built by :meth:`palooza.subdiv.mesh.Mesh.evaluator`: locates the patches, keeps only
    the control-vertex stencils those patches use, and precomputes the basis weights.
    Locations given as the same (u, v) pattern repeated face after face (e.g. an 8x8
    grid per face) take the fast path: locations on whole base-level patches are three
    dense GEMMs ``(3 B, 16) @ (16, L)`` writing the output in place; the few others
    (near extraordinary vertices) use per-location weights. ``dtype`` float32 halves
    the bytes written at about 1e-7 relative precision (float64 by default).
    """

    def __init__(self, table, face, u, v, dtype=np.float64):
        patch, s, t = locate(table, face, u, v)
        self.n = len(patch)
        self.dtype = np.dtype(dtype)
        used, cvs = np.unique(table.cvs[patch], return_inverse=True)
        self._stencils = table.stencils[used].astype(self.dtype).tocsr()
        cvs = cvs.reshape(-1, 16)
        scale = (1.0 / table.size[patch])[:, None]
        weights = patch_weights(s, t)
        self._weights = [weights[0], weights[1] * scale, weights[2] * scale]
        self._cvs = cvs
        self._blocks = None
        layout = _grid_blocks(table, patch, np.asarray(face).ravel(), np.asarray(u).ravel(),
                              np.asarray(v).ravel())
        if layout is not None:
            block_len, ref, rest = layout
            rows = slice(ref * block_len, (ref + 1) * block_len)
            grid = [w[rows].T.astype(self.dtype) for w in self._weights]
            self._blocks = (block_len, cvs[::block_len], rest, grid)
            self._weights = [w[rest] for w in self._weights]
            self._cvs = cvs[rest]

    def __call__(self, points):
        """(P, dPdu, dPdv), each (N, 3), at the locations for ``points`` (n_points, 3)."""
        cv_t = np.ascontiguousarray((self._stencils @ np.asarray(points, self.dtype)).T)
        out = np.empty((3, 3, self.n), dtype=self.dtype)
        rest = np.arange(self.n)
        if self._blocks is not None:
            block_len, block_cvs, rest, grid = self._blocks
            gathered = cv_t[:, block_cvs].reshape(-1, 16)
            for o in range(3):
                np.matmul(gathered, grid[o], out=out[o].reshape(-1, block_len))
        if len(rest):
            gathered = cv_t[:, self._cvs]
            for o in range(3):
                out[o][:, rest] = np.einsum("nk,xnk->xn", self._weights[o], gathered)
        return out[0].T, out[1].T, out[2].T


def _grid_blocks(table, patch, face, u, v):
    """Fast-path layout ``(L, ref, rest)`` when the locations are blocks of L on one
    ptex face each, all with the same (u, v) pattern, else None. Blocks inside one
    base-level patch are GEMM rows (``ref`` is one of them); ``rest`` lists the
    locations of the other blocks, evaluated one by one."""
    n = len(patch)
    change = np.flatnonzero(face[1:] != face[:-1])
    block_len = int(change[0] + 1) if len(change) else n
    if block_len < 4 or n % block_len:
        return None
    shape = (n // block_len, block_len)
    fb, ub, vb, pb = (a.reshape(shape) for a in (face, u, v, patch))
    if not ((fb == fb[:, :1]).all() and (ub == ub[0]).all() and (vb == vb[0]).all()):
        return None
    whole = (table.size[pb[:, 0]] == 1.0) & (pb == pb[:, :1]).all(axis=1)
    if not whole.any():
        return None
    rest = np.flatnonzero(np.repeat(~whole, block_len))
    return block_len, int(np.flatnonzero(whole)[0]), rest
