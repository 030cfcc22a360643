"""Mesh topology for dent pulling: triangulation, edges, rings, and input validation.

Plain arrays in, plain arrays out: ``V`` (n, 3) floats, ``F`` a list of index sequences
or an (m, k) array. Everything the pulling methods rely on is checked here, once.
"""

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from palooza.errors import PaloozaError


def triangulate(faces, V=None):
    """(m, 3) triangles from faces of any size, by fanning each polygon from one corner.

    faces: an (m, k) integer array or a sequence of index sequences (mixed sizes allowed).
    V: (n, 3) positions; when given, each polygon is fanned from the corner whose fan has
    the largest smallest triangle, so collinear corners (a quad split into two along an
    edge) never make a zero-area triangle. Triangles keep the polygon's winding and the
    vertices are untouched, so results map back one to one.
    """
    if isinstance(faces, np.ndarray) and faces.ndim == 2:
        groups = [faces.astype(np.int64)]
    else:
        faces = [np.asarray(f, dtype=np.int64).ravel() for f in faces]
        sizes = np.array([len(f) for f in faces])
        groups = [np.stack([f for f in faces if len(f) == k]) for k in np.unique(sizes)]
    if not groups or not len(groups[0]):
        raise PaloozaError("the mesh has no faces")
    return np.concatenate([_fan(g, V) for g in groups])


def _fan(faces, V):
    """Fan triangles of same-size polygons (m, k), from their best corner when V is given."""
    m, k = faces.shape
    if k < 3:
        raise PaloozaError(f"faces need at least 3 corners (got a face with {k})")
    start = np.zeros(m, dtype=np.int64)
    if V is not None and k > 3 and np.isfinite(V).all() and faces.min() >= 0 \
            and faces.max() < len(V):
        worst = np.stack([_fan_min_area(np.roll(faces, -r, axis=1), V) for r in range(k)], 1)
        start = np.argmax(worst, axis=1)
    rolled = faces[np.arange(m)[:, None], (start[:, None] + np.arange(k)) % k]
    return np.concatenate([rolled[:, [0, i, i + 1]] for i in range(1, k - 1)])


def _fan_min_area(faces, V):
    P = V[faces]
    areas = [np.linalg.norm(np.cross(P[:, i] - P[:, 0], P[:, i + 1] - P[:, 0]), axis=1)
             for i in range(1, faces.shape[1] - 1)]
    return np.min(areas, axis=0)


def half_edges(F):
    """(3m, 2) directed edges of the triangles, in face order (face f owns rows 3f..3f+2)."""
    return F[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)


def edge_keys(F, n):
    """(3m,) one integer per half-edge naming its undirected edge: min * n + max."""
    half = half_edges(F)
    return np.minimum(half[:, 0], half[:, 1]) * n + np.maximum(half[:, 0], half[:, 1])


def adjacency(F, n):
    """(n, n) symmetric 0/1 CSR matrix of vertex neighbours."""
    half = half_edges(F)
    a = sp.coo_matrix((np.ones(len(half)), (half[:, 0], half[:, 1])), shape=(n, n)).tocsr()
    return ((a + a.T) > 0).astype(np.float64)


def border_vertices(F, n):
    """(n,) mask of the vertices on an open border (on an edge with a single face)."""
    keys, counts = np.unique(edge_keys(F, n), return_counts=True)
    mask = np.zeros(n, dtype=bool)
    single = keys[counts == 1]
    mask[single // n] = True
    mask[single % n] = True
    return mask


def rings(A, seed, count):
    """Boolean masks of the ``count`` successive vertex rings around the mask ``seed``.

    A: adjacency from :func:`adjacency`. Ring 1 is every vertex next to ``seed`` and not
    in it, ring 2 the next layer, and so on.
    """
    inside = seed.copy()
    out = []
    for _ in range(count):
        ring = (A @ inside.astype(np.float64) > 0) & ~inside
        out.append(ring)
        inside = inside | ring
    return out


def validate(V, F, tol=1e-12):
    """Raise :class:`PaloozaError` on meshes the pulling methods cannot handle.

    Checks, in order: V is (n, 3) and finite; F indexes V; no degenerate triangle (a
    repeated corner or zero area, below ``tol`` times the mean squared edge length); no
    edge shared by more than two faces; no vertex whose faces form more than one fan.
    Messages name the offending vertices, faces or edges.
    """
    if V.ndim != 2 or V.shape[1] != 3 or len(V) == 0:
        raise PaloozaError(f"vertices must be an (n, 3) array (got shape {V.shape})")
    bad = np.flatnonzero(~np.isfinite(V).all(axis=1))
    if len(bad):
        raise PaloozaError(f"{len(bad)} vertices have NaN or infinite coordinates "
                           f"(first: {_first(bad)})")
    if F.min() < 0 or F.max() >= len(V):
        raise PaloozaError(f"faces index vertices outside 0..{len(V) - 1}")
    _check_degenerate(V, F, tol)
    _check_manifold(F, len(V))


def _first(items, k=5):
    return ", ".join(str(int(i)) for i in items[:k]) + (" ..." if len(items) > k else "")


def _check_degenerate(V, F, tol):
    repeated = (F[:, 0] == F[:, 1]) | (F[:, 1] == F[:, 2]) | (F[:, 2] == F[:, 0])
    e1, e2 = V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]
    area2 = np.linalg.norm(np.cross(e1, e2), axis=1)
    scale = np.mean(np.sum(e1 * e1, axis=1))
    bad = np.flatnonzero(repeated | (area2 <= tol * scale))
    if len(bad):
        raise PaloozaError(f"{len(bad)} degenerate faces (zero area or repeated corner), "
                           f"triangles {_first(bad)}")


def _check_manifold(F, n):
    half = half_edges(F)
    keys, inverse, counts = np.unique(edge_keys(F, n), return_inverse=True, return_counts=True)
    inverse = inverse.ravel()
    over = keys[counts > 2]
    if len(over):
        pairs = ", ".join(f"{k // n}-{k % n}" for k in over[:5])
        raise PaloozaError(f"non-manifold mesh: {len(over)} edges are shared by more than "
                           f"two faces (edges {pairs})")
    # Corners (face, vertex) around one vertex join when their faces share an edge there;
    # a manifold vertex has all its corners in one fan.
    order = np.argsort(inverse, kind="stable")
    paired = counts[inverse[order]] == 2
    first, second = order[paired][0::2], order[paired][1::2]
    fa, fb = first // 3, second // 3
    rows, cols = [], []
    for end in (0, 1):
        v = half[first, end]
        rows.append(3 * fa + np.argmax(F[fa] == v[:, None], axis=1))
        cols.append(3 * fb + np.argmax(F[fb] == v[:, None], axis=1))
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    graph = sp.coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(3 * len(F),) * 2)
    count, label = connected_components(graph, directed=False)
    fans = np.unique(F.ravel() * count + label) // count
    per_vertex = np.bincount(fans, minlength=n)
    bad = np.flatnonzero(per_vertex > 1)
    if len(bad):
        raise PaloozaError(f"non-manifold mesh: {len(bad)} vertices join separate fans of "
                           f"faces (vertices {_first(bad)})")
