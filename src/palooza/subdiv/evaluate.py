"""Locating ptex (face, u, v) in the patches and batched limit-surface evaluation.

``locate`` plays OpenSubdiv's ``Far::PatchMap``; :class:`Evaluator` precomputes
everything that depends only on topology and locations, so a new frame of points
costs one sparse stencil product and, for grids of locations, three dense GEMMs.
"""

from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, DTypeLike, NDArray

from palooza.errors import PaloozaError
from palooza.subdiv.basis import gregory_weights, patch_weights
from palooza.subdiv.patches import PatchTable

Jets = tuple[np.ndarray, np.ndarray, np.ndarray]  # (P, dPdu, dPdv), each (N, 3)

# Largest M * N * K of one GEMM call of the grid path: OpenBLAS takes products up to
# this size to its small-matrix kernels (no packing, each output written once; an
# (L, 16) x (16, 64) block above it is zeroed, then accumulated). On the benchmark,
# 976-row calls run the float32 GEMMs 1.7-2x faster than 977-row or unchunked ones.
_GEMM_SIZE = 1_000_000


def _interleave(x):
    """Spread the low 16 bits of ``x`` (int64) to the even bits: half a 2-D Morton code."""
    x = (x | (x << 8)) & 0x00FF00FF
    x = (x | (x << 4)) & 0x0F0F0F0F
    x = (x | (x << 2)) & 0x33333333
    return (x | (x << 1)) & 0x55555555


def _whole_face_patch(patch_face, depth, face):
    """The patch of each location whose ptex ``face`` is one whole patch, else -1."""
    whole = np.full(int(patch_face.max(initial=-1)) + 1, -1, dtype=np.int64)
    whole[patch_face[depth == 0]] = np.flatnonzero(depth == 0)
    known = (face >= 0) & (face < len(whole))
    return np.where(known, whole[np.where(known, face, 0)], -1)


def locate(table: PatchTable, face: ArrayLike, u: ArrayLike, v: ArrayLike
           ) -> tuple[NDArray[np.intp], NDArray[np.float64], NDArray[np.float64]]:
    """Patch holding each ptex location and the local (s, t) there.

    table: :class:`~palooza.subdiv.patches.PatchTable`; face, u, v: (N,) ptex faces
    and parameters in [0, 1]. Returns ``(patch, s, t)``; raises :class:`PaloozaError`
    for a location outside every patch (bad face index, hole, u or v out of range).

    The patches of a ptex face are the leaves of a quadtree over it, so on a Z-order
    (Morton) curve through its cells at the deepest level each patch is one interval,
    and the patches of all faces, ordered by (face, curve position), partition the
    keys: one binary search finds every location's patch (``Far::PatchMap`` walks the
    quadtree instead); faces that are one patch are looked up directly.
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
    patch = _whole_face_patch(table.face, depth, face)
    rest = np.flatnonzero(patch < 0)
    deepest = int(depth.max(initial=0))
    cell = np.rint(table.origin / table.size[:, None]).astype(np.int64)
    span = np.left_shift(1, 2 * (deepest - depth))
    start = (table.face.astype(np.int64) << 2 * deepest) | (
        ((_interleave(cell[:, 0]) << 1) | _interleave(cell[:, 1])) * span)
    order = np.argsort(start)
    start = start[order]
    # floor(u 2^D) >> (D - d) = floor(u 2^d): one deepest cell names the cell at every depth
    n = 1 << deepest
    iu = np.minimum((u[rest] * n).astype(np.int64), n - 1)
    iv = np.minimum((v[rest] * n).astype(np.int64), n - 1)
    key = (face[rest] << 2 * deepest) | (_interleave(iu) << 1) | _interleave(iv)
    if len(start):
        pos = np.clip(np.searchsorted(start, key, side="right") - 1, 0, len(start) - 1)
        patch[rest] = order[pos]
        missing = (key < start[pos]) | (key >= start[pos] + span[patch[rest]])
    else:
        missing = np.ones(len(rest), dtype=bool)
    if np.any(missing):
        i = int(rest[np.flatnonzero(missing)[0]])
        raise PaloozaError(
            f"location {i}: ptex face {face[i]} has no limit surface there (a hole, a "
            "boundary face with interpolateBoundary none, or no such face)"
        )
    s = (u - table.origin[patch, 0]) / table.size[patch]
    t = (v - table.origin[patch, 1]) / table.size[patch]
    return patch, s, t


def location_weights(table: PatchTable, patch: NDArray[np.intp], s: NDArray[np.float64],
                     t: NDArray[np.float64]) -> tuple[NDArray[np.int64], list[NDArray[np.float64]]]:
    """Control vertices (N, 20) and weights ``[w, w_u, w_v]`` (each (N, 20)) of P,
    dP/du, dP/dv at local (s, t) of ``patch``: B-spline patches fill 16 columns,
    Gregory end caps all 20 (derivatives are with respect to ptex u, v)."""
    n = len(patch)
    cvs = np.zeros((n, 20), dtype=np.int64)
    cvs[:, :16] = table.cvs[patch]
    weights = [np.zeros((n, 20)) for _ in range(3)]
    for out, w in zip(weights, patch_weights(s, t), strict=True):
        out[:, :16] = w
    if table.gregory is not None:
        g = np.flatnonzero(table.gregory[patch, 0] >= 0)
        cvs[g] = table.gregory[patch[g]]
        for out, w in zip(weights, gregory_weights(s[g], t[g]), strict=True):
            out[g] = w
    scale = (1.0 / table.size[patch])[:, None]
    return cvs, [weights[0], weights[1] * scale, weights[2] * scale]


def evaluate_patches(table: PatchTable, cv: NDArray[np.float64], patch: NDArray[np.intp],
                     s: NDArray[np.float64], t: NDArray[np.float64]) -> Jets:
    """P, dP/du, dP/dv (each (N, 3)) at local (s, t) of ``patch`` for control vertices
    ``cv`` (n_cv, 3); derivatives are with respect to ptex (u, v)."""
    cvs, weights = location_weights(table, patch, s, t)
    gathered = cv[cvs]
    return tuple(np.einsum("nk,nkx->nx", w, gathered) for w in weights)


class Evaluator:
    """Limit-surface evaluation at fixed ptex locations for any control-point positions.

    Built by :meth:`palooza.subdiv.mesh.Mesh.evaluator`; precomputes everything that
    depends only on topology and locations. Locations given as one (u, v) pattern of
    L points repeated face after face (e.g. an 8x8 grid per face) take the fast path:
    faces that are one regular patch are three dense GEMMs ``(3 B, 16) @ (16, L)``
    written straight into the output; each other face (next to an extraordinary
    vertex or a sharp feature) has a dense ``(3 L, R)`` matrix of limit stencils over
    its R supporting mesh points, shared by every face of the same configuration, so
    each configuration is one more GEMM, scattered back in one go. Other location
    sets use per-location patch weights.

    dtype: float64 (the default) or float32, which halves the bytes written and the
    time (about 1e-7 relative precision). threads: threads sharing the regular GEMMs
    (numpy releases the GIL in them); 1 matches OpenSubdiv's single-threaded
    LimitStencilTable. An evaluator keeps scratch buffers: call one from one thread
    at a time.
    """

    def __init__(self, table: PatchTable, face: ArrayLike, u: ArrayLike, v: ArrayLike,
                 dtype: DTypeLike = np.float64, threads: int = 1) -> None:
        face = np.asarray(face, dtype=np.int64).ravel()
        u = np.asarray(u, dtype=float).ravel()
        v = np.asarray(v, dtype=float).ravel()
        patch, s, t = locate(table, face, u, v)
        self.n = len(patch)
        self.n_points = table.stencils.shape[1]
        self.dtype = np.dtype(dtype)
        layout = _grid_blocks(table, patch, face, u, v)
        self._grid = None if layout is None else _GridPath(table, patch, s, t, *layout,
                                                           self.dtype, threads)
        if self._grid is None:
            cvs, weights = location_weights(table, patch, s, t)
            used, cvs = np.unique(cvs, return_inverse=True)
            self._stencils = table.stencils[used].astype(self.dtype).tocsr()
            self._cvs = cvs.reshape(-1, 20)
            self._weights = [w.astype(self.dtype) for w in weights]

    def empty(self) -> NDArray[Any]:
        """A (3, 3, N) output buffer for ``__call__(points, out=...)``."""
        return np.empty((3, 3, self.n), dtype=self.dtype)

    def __call__(self, points: ArrayLike, out: NDArray[Any] | None = None) -> Jets:
        """(P, dPdu, dPdv), each (N, 3), at the locations for ``points`` (n_points, 3).

        out: optional buffer from :meth:`empty` to write into (frame after frame,
        saving the page faults of a fresh allocation); the results are views of it.
        """
        points = np.ascontiguousarray(points, dtype=self.dtype)
        if points.shape != (self.n_points, 3):
            raise PaloozaError(f"points must have shape ({self.n_points}, 3), got {points.shape}")
        if out is None:
            out = self.empty()
        elif out.shape != (3, 3, self.n) or out.dtype != self.dtype:
            raise PaloozaError(f"out must be a ({3}, {3}, {self.n}) {self.dtype} array")
        if self._grid is not None:
            self._grid(points, out)
        else:
            gathered = np.ascontiguousarray((self._stencils @ points).T)[:, self._cvs]
            for o in range(3):
                out[o] = np.einsum("nk,xnk->xn", self._weights[o], gathered)
        return out[0].T, out[1].T, out[2].T


class _GridPath:
    """The fast path of :class:`Evaluator` for blocks of one (u, v) pattern per face."""

    def __init__(self, table, patch, s, t, block_len, ref, whole, dtype, threads):
        n_blocks = len(patch) // block_len
        self.threads = threads
        self._pool = ThreadPoolExecutor(threads) if threads > 1 else None
        self.block_len = block_len
        rows = np.arange(ref * block_len, (ref + 1) * block_len)
        _, weights = location_weights(table, patch[rows], s[rows], t[rows])
        self.grid = [np.ascontiguousarray(w[:, :16].T, dtype=dtype) for w in weights]
        # blocks off the GEMM path borrow the reference block's patch: no extra CVs
        block_patch = np.where(whole, patch[::block_len], patch[rows[0]])
        used, block_cvs = np.unique(table.cvs[block_patch], return_inverse=True)
        self.stencils = table.stencils[used].astype(dtype).tocsr()
        # flat (x, block) rows of the 16 control-vertex coordinates, read from (n, 3)
        self.gather = (3 * block_cvs.reshape(1, n_blocks, 16)
                       + np.arange(3).reshape(3, 1, 1)).reshape(-1, 16)
        irregular = np.flatnonzero(~whole)
        rest = (irregular[:, None] * block_len + np.arange(block_len)).ravel()
        # each configuration's faces are consecutive (x, face) rows of one gathered
        # matrix, and go back to their (x, face) rows of the output in one scatter
        self.classes, gather, rows_out, start = [], [], [], 0
        for members, support, m in _stencil_classes(table, patch[rest], s[rest], t[rest],
                                                    block_len):
            faces = irregular[members]
            stop = start + 3 * len(faces)
            # one (R, L) matrix per output, so each lands contiguous in its own rows
            self.classes.append((faces, slice(start, stop),
                                 [np.ascontiguousarray(w.T, dtype=dtype) for w in np.split(m, 3)]))
            gather.append((3 * support[None] + np.arange(3)[:, None, None])
                          .reshape(-1, support.shape[1]))
            rows_out.append((np.arange(3)[:, None] * n_blocks + faces).ravel())
            start = stop
        self.class_gather = np.concatenate(gather) if gather else np.zeros((0, 1), int)
        self.class_rows = np.concatenate(rows_out) if rows_out else np.zeros(0, int)
        # scratch reused call after call (a fresh one page-faults every frame); the
        # gathers use mode="clip" because numpy buffers take(out=) under mode="raise"
        self._gathered = np.empty(self.gather.shape, dtype=dtype)
        self._local = np.empty(self.class_gather.shape, dtype=dtype)
        self._res = np.empty((3, len(self.class_rows), block_len), dtype=dtype)
        self.chunk = max(1, _GEMM_SIZE // (16 * block_len))

    def __call__(self, points, out):
        cv = (self.stencils @ points).ravel()
        gathered = np.take(cv, self.gather, out=self._gathered, mode="clip")
        rows = out.reshape(3, -1, self.block_len)
        if self._pool is None:
            self._products(gathered, rows, 0, len(gathered))
        else:
            bounds = np.linspace(0, len(gathered), self.threads + 1).astype(int)
            list(self._pool.map(self._products, [gathered] * self.threads,
                                [rows] * self.threads, bounds[:-1], bounds[1:]))
        if self.classes:
            local = np.take(points.ravel(), self.class_gather, out=self._local, mode="clip")
            for _, span, matrices in self.classes:
                for o, matrix in enumerate(matrices):
                    np.matmul(local[span], matrix, out=self._res[o, span])
            for o in range(3):
                rows[o, self.class_rows] = self._res[o]

    def _products(self, gathered, rows, lo, hi):
        """Rows ``lo:hi`` of the three GEMMs, ``self.chunk`` rows per call."""
        for start in range(lo, hi, self.chunk):
            stop = min(start + self.chunk, hi)
            for o in range(3):
                np.matmul(gathered[start:stop], self.grid[o], out=rows[o, start:stop])


def _patch_slots(table, patch):
    """(n, 20) control vertices of each patch as :func:`location_weights` orders them
    (B-spline patches: 16, then -1 for the four unused slots; Gregory end caps: 20)."""
    slots = np.full((len(patch), 20), -1, dtype=np.int64)
    slots[:, :16] = table.cvs[patch]
    if table.gregory is not None:
        g = table.gregory[patch, 0] >= 0
        slots[g] = table.gregory[patch[g]]
    return slots


def _first_use(values):
    """The distinct values of each row of ``values`` (B, K) in order of first use,
    and each entry's rank among them; negative entries are unused (rank -1).

    Faces of one configuration meet their sub-patches and control vertices in the
    same order, so a rank names a role in the face. Returns ``(distinct (B, D)
    padded with -1, rank (B, K))``.
    """
    n_rows, n_cols = values.shape
    row = np.repeat(np.arange(n_rows), n_cols)
    used = values.ravel() >= 0
    key = row[used] * (int(values.max()) + 1) + values.ravel()[used]
    _, first, inverse = np.unique(key, return_index=True, return_inverse=True)
    order = np.argsort(first)
    row_of = row[used][first[order]]
    rank_sorted = np.arange(len(order)) - np.searchsorted(row_of, np.arange(n_rows))[row_of]
    rank_of = np.empty(len(order), dtype=np.int64)
    rank_of[order] = rank_sorted
    distinct = np.full((n_rows, int(rank_sorted.max()) + 1), -1, dtype=np.int64)
    distinct[row_of, rank_sorted] = values.ravel()[used][first[order]]
    rank = np.full(n_rows * n_cols, -1, dtype=np.int64)
    rank[used] = rank_of[inverse.ravel()]
    return distinct, rank.reshape(n_rows, n_cols)


def _block_stencils(table, cvs):
    """Dense stencils of each block's control vertices over its own mesh points.

    cvs: (B, S) control vertices (-1: unused). Returns ``(support (B, R), dense
    (B, S, R))``: the R mesh points each block depends on (padded with point 0 at
    weight 0), in a canonical order (sorted by a random projection of each point's
    column of weights, so equal configurations list their points in the same order),
    and each control vertex's weights on them.
    """
    n_blocks, n_slots = cvs.shape
    valid = (cvs >= 0).ravel()
    rows = table.stencils[np.maximum(cvs.ravel(), 0)]
    rows.data[np.repeat(~valid, np.diff(rows.indptr))] = 0.0
    rows.eliminate_zeros()
    # one row per block: a random projection of each of its points' slot weights,
    # rounded so that equal configurations sort alike despite rounding noise
    weight = np.tile(np.random.default_rng(0).normal(size=n_slots), n_blocks)
    to_block = sp.csr_matrix((weight, np.arange(n_blocks * n_slots),
                              np.arange(0, n_blocks * n_slots + 1, n_slots)),
                             shape=(n_blocks, n_blocks * n_slots))
    projected = (to_block @ rows).tocsr()
    projected.sort_indices()
    per_block = np.diff(projected.indptr)
    block_of = np.repeat(np.arange(n_blocks), per_block)
    order = np.lexsort((np.round(projected.data, 9), block_of))
    rank = np.empty(projected.nnz, dtype=np.int64)
    rank[order] = np.arange(projected.nnz) - np.repeat(projected.indptr[:-1], per_block)
    width = max(int(per_block.max()), 1)
    support = np.zeros((n_blocks, width), dtype=np.int64)
    support[block_of, rank] = projected.indices
    # each stencil entry's rank in its block's support, read from a (block, point) table
    lookup = sp.csr_array((rank + 1.0, projected.indices, projected.indptr),
                          shape=projected.shape)
    row = np.repeat(np.arange(rows.shape[0]), np.diff(rows.indptr))
    at = lookup[row // n_slots, rows.indices].astype(np.int64) - 1
    dense = np.zeros((n_blocks, n_slots, width))
    dense.reshape(-1)[row * width + at] = rows.data
    return support, dense


def _equal_groups(arrays, tol):
    """Group the rows of ``arrays`` (B, ...) that agree within ``tol``: hashed by a
    random projection of their rounded values, checked against each group's first
    member (a row that differs, a hash collision, stands alone). Yields member index arrays."""
    flat = arrays.reshape(len(arrays), -1)
    keys = np.round(flat, 9) @ np.random.default_rng(1).normal(size=flat.shape[1])
    _, first, group = np.unique(keys, return_index=True, return_inverse=True)
    group = group.ravel()
    alone = np.abs(flat - flat[first[group]]).max(axis=1) > tol
    group = np.where(alone, len(first) + np.arange(len(group)), group)
    _, group = np.unique(group, return_inverse=True)
    group = group.ravel()
    for g in range(int(group.max()) + 1):
        yield np.flatnonzero(group == g)


def _stencil_classes(table, patch, s, t, block_len):
    """Blocks of ``block_len`` locations (one irregular ptex face each) grouped by
    their limit stencils, each group's stencils computed once.

    A block's limit stencils are ``W @ S``: W, the patch weights of its locations on
    the control vertices of its patches (set by where the locations fall in which
    kind of patch), and S, those control vertices' stencils over the mesh points.
    Faces with the same local configuration (valences, sharpness, orientation in
    ptex) have equal W and equal S once the points are in a canonical order, so they
    are grouped on both before any product. Returns a list of ``(members, support
    (len(members), R), matrix (3 L, R))``, R common to all groups (padded with point 0
    at weight 0).
    """
    n_blocks = len(patch) // block_len
    if n_blocks == 0:
        return []
    patches, patch_rank = _first_use(patch.reshape(n_blocks, block_len))
    slots = _patch_slots(table, np.maximum(patches, 0).ravel()).reshape(n_blocks, -1, 20)
    slots = np.where(patches[:, :, None] >= 0, slots, -1).reshape(n_blocks, -1)
    cvs, cv_rank = _first_use(slots)
    gregory = np.zeros(len(patch)) if table.gregory is None else table.gregory[patch, 0] >= 0
    layout = np.concatenate([
        np.stack([patch_rank.ravel(), s, t, table.size[patch], gregory], axis=1)
        .reshape(n_blocks, -1), cv_rank], axis=1)
    support, dense = _block_stencils(table, cvs)
    classes = []
    for same_layout in _equal_groups(layout, 0.0):
        rows = np.arange(block_len) + same_layout[0] * block_len
        _, weights = location_weights(table, patch[rows], s[rows], t[rows])
        slot = patch_rank[same_layout[0]][:, None] * 20 + np.arange(20)
        columns = cv_rank[same_layout[0]][slot]
        W = np.zeros((3 * block_len, cvs.shape[1] + 1))  # column -1: unused slots
        for o, w in enumerate(weights):
            W[o * block_len + np.arange(block_len)[:, None], columns] = w
        for members in _equal_groups(dense[same_layout], 1e-10):
            members = same_layout[members]
            classes.append((members, support[members], W[:, :-1] @ dense[members[0]]))
    return classes


def _grid_blocks(table: PatchTable, patch: NDArray[np.intp], face: NDArray[np.int64],
                 u: NDArray[np.float64], v: NDArray[np.float64]
                 ) -> tuple[int, int, NDArray[np.bool_]] | None:
    """Fast-path layout ``(L, ref, whole)`` when the locations are blocks of L on one
    ptex face each, all with the same (u, v) pattern, else None: ``whole`` (B,) marks
    the blocks inside one base-level patch (GEMM rows), ``ref`` is one of them."""
    n = len(patch)
    change = np.flatnonzero(face[1:] != face[:-1])
    block_len = int(change[0] + 1) if len(change) else n
    if block_len < 4 or n % block_len:
        return None
    shape = (n // block_len, block_len)
    fb, pb = face.reshape(shape), patch.reshape(shape)
    ub, vb = u.reshape(shape), v.reshape(shape)
    if not ((fb == fb[:, :1]).all() and (ub == ub[0]).all() and (vb == vb[0]).all()):
        return None
    whole = (table.size[pb[:, 0]] == 1.0) & (pb == pb[:, :1]).all(axis=1)
    if not whole.any():
        return None
    return block_len, int(np.flatnonzero(whole)[0]), whole
