"""A bounding-volume hierarchy over axis-aligned boxes, built and traversed with numpy.

The limit-surface queries (:mod:`palooza.subdiv.queries`) cull patches with it; it knows
nothing about patches, only boxes and the items they bound.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def morton_codes(points: NDArray[np.float64], lo: NDArray[np.float64], hi: NDArray[np.float64]
                 ) -> NDArray[np.int64]:
    """30-bit Morton (Z-order) codes of ``points`` (n, 3) quantised in the box [lo, hi].

    The cells are cubes (the box's largest side over 1024), so a flat ground is split
    along its two long axes rather than as often along its thin one.
    """
    extent = max(float(np.max(hi - lo)), 1e-300)
    cell = np.clip(((points - lo) / extent * 1024.0).astype(np.int64), 0, 1023)
    return (_spread_bits(cell[:, 0]) << 2) | (_spread_bits(cell[:, 1]) << 1) | _spread_bits(
        cell[:, 2])


def _spread_bits(x):
    """Insert two zero bits after each of the low 10 bits of ``x`` (int64)."""
    x = (x | (x << 16)) & 0x030000FF
    x = (x | (x << 8)) & 0x0300F00F
    x = (x | (x << 4)) & 0x030C30C3
    return (x | (x << 2)) & 0x09249249


def inverse_directions(directions: NDArray[np.float64]) -> NDArray[np.float64]:
    """``1 / directions`` per axis for :func:`ray_box_interval`: +inf for a zero component
    of either sign, so the slab test needs only one convention."""
    with np.errstate(divide="ignore"):
        return 1.0 / np.where(directions == 0.0, 0.0, directions)


def ray_box_interval(origins: NDArray[np.float64], inv_directions: NDArray[np.float64],
                     lo: NDArray[np.float64], hi: NDArray[np.float64]
                     ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Entry and exit ray parameters of rays (..., 3) through boxes [lo, hi] (..., 3).

    The slab method (Kay & Kajiya 1986); ``inv_directions`` from
    :func:`inverse_directions`. A ray misses where entry > exit.
    """
    with np.errstate(invalid="ignore"):
        t1 = (lo - origins) * inv_directions
        t2 = (hi - origins) * inv_directions
    # 0 * inf: a ray parallel to a slab, starting in one of its planes, is inside it.
    t1 = np.where(np.isnan(t1), -np.inf, t1)
    t2 = np.where(np.isnan(t2), np.inf, t2)
    near, far = np.minimum(t1, t2), np.maximum(t1, t2)
    entry = np.maximum(np.maximum(near[..., 0], near[..., 1]), near[..., 2])
    exit_ = np.minimum(np.minimum(far[..., 0], far[..., 1]), far[..., 2])
    return entry, exit_


class BVH:
    """A linear BVH: boxes ordered along a Morton curve, merged pairwise level by level.

    The construction of Lauterbach et al. 2009 ("Fast BVH construction on GPUs") in its
    simplest form: the item boxes are sorted by the Morton code of their centres, padded
    to a power of two (repeating the last), and each level's node is the union of two
    consecutive nodes of the level below, so building is a sort and ``log2(n)``
    vectorised reductions.

    lo, hi: (n, 3) corners of the item boxes. ``levels_lo[k]``, ``levels_hi[k]`` hold the
    ``2 ** k`` node boxes of level k (level 0 is the root, the last level the leaves);
    the children of node i are nodes 2i and 2i+1 of the next level.
    """

    def __init__(self, lo: ArrayLike, hi: ArrayLike) -> None:
        lo = np.asarray(lo, dtype=float)
        hi = np.asarray(hi, dtype=float)
        self.size = len(lo)
        self.depth = max(int(np.ceil(np.log2(max(self.size, 1)))), 0)
        width = 1 << self.depth
        codes: NDArray[np.int64] | list[int] = (
            morton_codes((lo + hi) / 2, lo.min(axis=0), hi.max(axis=0)) if self.size else [])
        order = np.argsort(codes, kind="stable")
        # Padding repeats the last item: its duplicates change no box and no answer.
        self.order = np.concatenate((order, np.full(width - self.size, order[-1]))) if \
            self.size else order
        self.levels_lo, self.levels_hi = [lo[self.order]], [hi[self.order]]
        while len(self.levels_lo[0]) > 1:
            below_lo, below_hi = self.levels_lo[0], self.levels_hi[0]
            self.levels_lo.insert(0, np.minimum(below_lo[0::2], below_lo[1::2]))
            self.levels_hi.insert(0, np.maximum(below_hi[0::2], below_hi[1::2]))
        # [lo, -hi] per node: an overlap test is then one sum and one max (see overlaps).
        self._signed = [np.concatenate((lo, -hi), axis=1)
                        for lo, hi in zip(self.levels_lo, self.levels_hi, strict=True)]

    def overlaps(self, lo: ArrayLike, hi: ArrayLike) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
        """(box, leaf) pairs where boxes [lo, hi] (m, 3) overlap (or touch) leaf boxes;
        ``self.order[leaf]`` are the items (the last item may repeat).

        Breadth-first over all boxes at once: the frontier of (box, node) pairs moves
        down one level per step, keeping the overlapping pairs. Boxes a and b overlap
        where ``[lo_b, -hi_b] + [-hi_a, lo_a] <= 0`` in all six components, one sum and
        one max per pair. An empty box (lo = inf, hi = -inf) overlaps nothing.
        """
        key = np.concatenate((-np.asarray(hi, dtype=float), np.asarray(lo, dtype=float)),
                             axis=1)
        query = np.arange(len(key))
        node = np.zeros(len(query), dtype=np.int64)
        if self.size == 0:
            return query[:0], node
        for level in range(self.depth + 1):
            if level:
                query = np.repeat(query, 2)
                node = (2 * node[:, None] + np.array([0, 1])).ravel()
            keep = (self._signed[level][node] + key[query]).max(axis=1) <= 0.0
            query, node = query[keep], node[keep]
        return query, node
