"""Polygon meshes as plain arrays: validation, manifold checks, triangulation, adjacency.

Faces are USD's ``faceVertexCounts`` / ``faceVertexIndices`` (``counts``, ``indices``);
corner ``h`` of the flat list is also half-edge ``h``, from ``indices[h]`` to the next
corner of its face (OpenSubdiv's Vtr numbering). Manifold means what Botsch et al.,
*Polygon Mesh Processing* (2010), section 1.3, call a 2-manifold with boundary: every
edge in one or two faces, the faces around every vertex one fan. Numeric layer (numpy
and scipy only): subdiv builds its half-edge tables on it, dent and the viewer triangulate
with it.
"""

from __future__ import annotations

import hashlib
import itertools
import threading
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray
from scipy.sparse.csgraph import connected_components

from palooza.errors import PaloozaError

Ints = NDArray[np.int64]
Floats = NDArray[np.float64]
Mask = NDArray[np.bool_]
# Faces as an (m, k) integer array or a sequence of index sequences (mixed sizes).
Faces = NDArray[np.integer[Any]] | Sequence[Sequence[int]] | Sequence[NDArray[np.integer[Any]]]

__all__ = [
    "adjacency",
    "best_fan_corners",
    "border_vertices",
    "check_degenerate",
    "check_edges",
    "check_fans",
    "check_manifold",
    "check_orientation",
    "corners",
    "edge_table",
    "face_arrays",
    "face_offsets",
    "fan_faces",
    "fan_triangles",
    "half_edges",
    "orient",
    "rings",
    "triangulate",
    "twins",
    "validate",
    "validate_triangles",
]


def face_arrays(faces: Faces) -> tuple[Ints, Ints]:
    """``(counts, indices)`` int64 arrays of faces given as an (m, k) integer array or a
    sequence of index sequences (mixed sizes allowed).

    Raises :class:`PaloozaError` when there is no face or a face has fewer than 3 corners.
    """
    if isinstance(faces, np.ndarray) and faces.ndim == 2:
        counts = np.full(len(faces), faces.shape[1], dtype=np.int64)
        indices = faces.astype(np.int64).ravel()
    elif isinstance(faces, np.ndarray) and faces.dtype != object:
        raise PaloozaError(f"faces must be an (m, k) array or a sequence of index sequences "
                           f"(got shape {faces.shape})")
    else:
        counts = np.fromiter(map(len, faces), dtype=np.int64, count=len(faces))
        indices = np.fromiter(itertools.chain.from_iterable(faces), dtype=np.int64,
                              count=int(counts.sum()))
    _check_face_sizes(counts)
    return counts, indices


def face_offsets(counts: ArrayLike) -> Ints:
    """(m + 1,) start of each face in the flat index list, then the list's length."""
    return np.concatenate(([0], np.cumsum(counts)))


def corners(counts: Ints) -> tuple[Ints, Ints, Ints]:
    """``(face, next, prev)``, each (H,): the face of every corner of the flat list and
    the corners after and before it in that face (its half-edge runs to ``next``)."""
    offsets = face_offsets(counts)
    face = np.repeat(np.arange(len(counts)), counts)
    local = np.arange(offsets[-1]) - offsets[face]
    return (face, offsets[face] + (local + 1) % counts[face],
            offsets[face] + (local - 1) % counts[face])


def half_edges(counts: Ints, indices: ArrayLike) -> Ints:
    """(H, 2) directed edges of the faces: row ``h`` runs from corner ``h`` to the next
    corner of its face (face f owns rows ``offsets[f]`` to ``offsets[f + 1] - 1``)."""
    indices = np.asarray(indices, dtype=np.int64)
    return np.stack((indices, indices[corners(counts)[1]]), axis=1)


def edge_table(half: Ints, n: int) -> tuple[Ints, Ints, Ints]:
    """Undirected edges of the directed edges ``half`` (H, 2) over ``n`` vertices.

    Returns ``(edges (E, 2), edge (H,), count (E,))``: the distinct edges as (low, high)
    vertex pairs in lexicographic order, the edge of each directed edge, and how many
    directed edges (faces, on a valid mesh) each edge has.
    """
    lo, hi = np.minimum(half[:, 0], half[:, 1]), np.maximum(half[:, 0], half[:, 1])
    keys, edge, count = np.unique(lo * n + hi, return_inverse=True, return_counts=True)
    return np.stack(divmod(keys, n), axis=1), edge.ravel(), count


def twins(edge: Ints, count: Ints) -> Ints:
    """(H,) the other half-edge of each edge that has exactly two (Vtr's edge-face
    relation), else -1 (a border edge). edge, count: from :func:`edge_table`."""
    order = np.argsort(edge, kind="stable")
    starts = np.concatenate(([0], np.cumsum(count)))[:-1]
    first, second = order[starts], order[np.minimum(starts + 1, len(order) - 1)]
    paired = count == 2
    twin = np.full(len(edge), -1, dtype=np.int64)
    twin[first[paired]] = second[paired]
    twin[second[paired]] = first[paired]
    return twin


def validate(points: ArrayLike, counts: ArrayLike, indices: ArrayLike
             ) -> tuple[Floats, Ints, Ints]:
    """Check a polygon mesh; return it as float64 (n, 3) points, int64 counts and indices.

    Raises :class:`PaloozaError`, naming the problem and where, when: points are not an
    (n, 3) array or not finite; there is no face or a face has fewer than 3 corners;
    counts do not sum to the number of indices; an index is outside the points; a face
    uses a vertex twice. Manifoldness is :func:`check_manifold`'s.
    """
    points = np.asarray(points, dtype=float)
    counts = np.asarray(counts).astype(np.int64).ravel()
    indices = np.asarray(indices).astype(np.int64).ravel()
    if points.ndim != 2 or points.shape[1] != 3 or len(points) == 0:
        raise PaloozaError(f"points must be an (n, 3) array (got shape {points.shape})")
    bad = np.flatnonzero(~np.isfinite(points).all(axis=1))
    if len(bad):
        raise PaloozaError(f"{len(bad)} points have NaN or infinite coordinates "
                           f"(first: {_first(bad)})")
    _check_face_sizes(counts)
    if counts.sum() != len(indices):
        raise PaloozaError(f"faceVertexCounts sum to {counts.sum()} but there are "
                           f"{len(indices)} faceVertexIndices")
    face = np.repeat(np.arange(len(counts)), counts)
    out = np.flatnonzero((indices < 0) | (indices >= len(points)))
    if len(out):
        h = out[0]
        raise PaloozaError(f"face {face[h]} uses vertex {indices[h]}, out of range for "
                           f"{len(points)} points")
    order = np.lexsort((indices, face))
    dup = (face[order][1:] == face[order][:-1]) & (indices[order][1:] == indices[order][:-1])
    if np.any(dup):
        h = order[np.flatnonzero(dup)[0]]
        raise PaloozaError(f"face {face[h]} uses vertex {indices[h]} more than once")
    return points, counts, indices


def validate_triangles(points: ArrayLike, triangles: Faces, tol: float = 1e-12) -> None:
    """Check a triangle mesh: :func:`validate`, :func:`check_degenerate` and
    :func:`check_manifold` (orientation free), raising :class:`PaloozaError`."""
    points, counts, indices = validate(points, np.full(len(triangles), 3), triangles)
    check_degenerate(points, indices.reshape(-1, 3), tol)
    check_manifold(counts, indices, len(points))


def check_degenerate(points: Floats, triangles: Ints, tol: float = 1e-12) -> None:
    """Raise :class:`PaloozaError` at triangles of zero area: twice the area at most
    ``tol`` times the mean squared length of the triangles' first edges."""
    e1 = points[triangles[:, 1]] - points[triangles[:, 0]]
    e2 = points[triangles[:, 2]] - points[triangles[:, 0]]
    area2 = np.linalg.norm(np.cross(e1, e2), axis=1)
    bad = np.flatnonzero(area2 <= tol * np.mean(np.sum(e1 * e1, axis=1)))
    if len(bad):
        raise PaloozaError(f"{len(bad)} degenerate faces (zero area), triangles {_first(bad)}")


def check_manifold(counts: Ints, indices: Ints, n: int) -> None:
    """Raise :class:`PaloozaError` unless faces (counts, indices) over ``n`` vertices
    are manifold: :func:`check_edges`, then :func:`check_fans`. Orientation may differ
    across an edge (:func:`check_orientation` is the check for meshes that need it)."""
    _, nxt, _ = corners(counts)
    half = np.stack((indices, indices[nxt]), axis=1)
    edges, edge, count = edge_table(half, n)
    check_edges(edges, count)
    check_fans(indices, nxt, twins(edge, count), n)


def check_edges(edges: Ints, count: Ints) -> None:
    """Raise :class:`PaloozaError` at edges shared by more than two faces, the edge
    condition of a manifold (``edges``, ``count`` from :func:`edge_table`)."""
    over = np.flatnonzero(count > 2)
    if len(over):
        pairs = ", ".join(f"{a}-{b}" for a, b in edges[over[:5]].tolist())
        raise PaloozaError(f"non-manifold mesh: {len(over)} edges are shared by more than "
                           f"two faces (edges {pairs})")


def check_orientation(indices: Ints, nxt: Ints, face: Ints, twin: Ints) -> None:
    """Raise :class:`PaloozaError` where two faces run a shared edge the same way, so
    their orientations disagree: OpenSubdiv (and subdiv) need every edge's two
    half-edges opposite. ``nxt``, ``face`` from :func:`corners`, ``twin`` from
    :func:`twins`."""
    same = np.flatnonzero((twin >= 0) & (indices == indices[np.maximum(twin, 0)]))
    if len(same):
        h = same[0]
        raise PaloozaError(f"inconsistent face orientation: faces {face[h]} and "
                           f"{face[twin[h]]} run edge {indices[h]}-{indices[nxt[h]]} the "
                           "same way")


def check_fans(indices: Ints, nxt: Ints, twin: Ints, n: int) -> None:
    """Raise :class:`PaloozaError` at vertices whose faces form more than one fan (two
    cones meeting at their tips, a "bowtie"), open or closed: the vertex condition of a
    manifold.

    The corners at a vertex join where their faces share an edge there (both ends of
    each twin pair, either orientation); a manifold vertex has one connected set of
    corners (connected components of that corner graph).
    """
    h = np.flatnonzero(twin > np.arange(len(twin)))
    t = twin[h]
    same_way = indices[t] == indices[h]
    rows = np.concatenate((h, nxt[h]))
    cols = np.concatenate((np.where(same_way, t, nxt[t]), np.where(same_way, nxt[t], t)))
    graph = sp.coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(len(indices),) * 2)
    count, label = connected_components(graph, directed=False)
    per_vertex = np.bincount(np.unique(indices * count + label) // count, minlength=n)
    bad = np.flatnonzero(per_vertex > 1)
    if len(bad):
        raise PaloozaError(f"non-manifold mesh: {len(bad)} vertices join separate fans of "
                           f"faces (vertices {_first(bad)})")


def fan_triangles(counts: ArrayLike, indices: ArrayLike, start: ArrayLike | None = None) -> Ints:
    """(t, 3) triangles of polygons (counts, indices), face by face, each fanned from one
    corner: corners ``(s, s+1, s+2), (s, s+2, s+3), ...`` of face f (mod its size), with
    ``s = start[f]`` (default 0). Triangles keep their polygon's winding; faces need 3
    or more corners (:func:`validate`). :func:`fan_faces` names each triangle's face.
    """
    counts = np.asarray(counts, dtype=np.int64)
    indices = np.asarray(indices, dtype=np.int64)
    face = fan_faces(counts)
    k = np.arange(len(face)) - face_offsets(counts - 2)[face]
    first = face_offsets(counts)[face]
    s = 0 if start is None else np.asarray(start)[face]
    return np.stack([indices[first + (s + j) % counts[face]] for j in (0, k + 1, k + 2)],
                    axis=1)


def fan_faces(counts: ArrayLike) -> NDArray[np.intp]:
    """(t,) face of each triangle of :func:`fan_triangles`: f repeated counts[f] - 2 times."""
    counts = np.asarray(counts, dtype=np.int64)
    return np.repeat(np.arange(len(counts)), counts - 2)


def best_fan_corners(points: ArrayLike, counts: ArrayLike, indices: ArrayLike) -> Ints:
    """(m,) the corner to fan each polygon from: the one whose fan's smallest triangle is
    largest (a max-min area choice among the polygon's fans), so collinear corners (a
    quad split in two along an edge, a straight middle corner) never make a zero-area
    triangle. Triangles start at corner 0, and so does every face when points are not
    (n, 3), not finite or not indexed by the faces.
    """
    counts = np.asarray(counts, dtype=np.int64)
    indices = np.asarray(indices, dtype=np.int64)
    points = np.asarray(points, dtype=float)
    start = np.zeros(len(counts), dtype=np.int64)
    usable = (points.ndim == 2 and points.shape[-1] == 3 and np.isfinite(points).all()
              and len(indices) and indices.min() >= 0 and indices.max() < len(points))
    if not usable:
        return start
    offsets = face_offsets(counts)
    for k in np.unique(counts[counts > 3]):
        rows = np.flatnonzero(counts == k)
        faces = indices[offsets[rows, None] + np.arange(k)]
        worst = np.stack([_smallest_fan_area(points, np.roll(faces, -r, axis=1))
                          for r in range(k)], axis=1)
        start[rows] = np.argmax(worst, axis=1)
    return start


def _smallest_fan_area(points: Floats, faces: Ints) -> Floats:
    """(m,) twice the area of the smallest triangle of each face (m, k) fanned from corner 0."""
    P = points[faces]
    areas = [np.linalg.norm(np.cross(P[:, i] - P[:, 0], P[:, i + 1] - P[:, 0]), axis=1)
             for i in range(1, faces.shape[1] - 1)]
    return np.min(areas, axis=0)


def triangulate(faces: Faces, points: ArrayLike | None = None) -> Ints:
    """(t, 3) triangles of faces in any form :func:`face_arrays` takes, fanned from
    corner 0 or, given points, from :func:`best_fan_corners`.

    Triangles keep the polygon's winding and the vertices are untouched, so results map
    back one to one. They come sorted by polygon size, then position in the fan, then
    face (for quads: every first triangle, then every second): dent's solvers sum over
    triangles in this order, and their results depend on it in the last bits.
    """
    counts, indices = face_arrays(faces)
    start = None if points is None else best_fan_corners(points, counts, indices)
    face = fan_faces(counts)
    position = np.arange(len(face)) - face_offsets(counts - 2)[face]
    order = np.lexsort((face, position, counts[face]))
    return fan_triangles(counts, indices, start)[order]


def orient(triangles: Ints, n: int) -> Ints:
    """(t, 3) the triangles, some reversed, so that every edge's two faces run it opposite
    ways: one orientation per connected orientable piece, the one most of its triangles
    already have (a piece that cannot be oriented, a Moebius strip, is left as it is).

    Each triangle is a node twice over, kept and reversed; an edge run the same way by
    its two faces joins each one's kept node to the other's reversed node, an edge run
    opposite ways joins like to like. On this double cover an orientable piece falls
    into two components, each a consistent orientation of the whole piece (connected
    components instead of a walk over the faces).
    """
    t = len(triangles)
    half = half_edges(np.full(t, 3), triangles.ravel())
    _, edge, count = edge_table(half, n)
    twin = twins(edge, count)
    h = np.flatnonzero(twin > np.arange(len(twin)))
    a, b = h // 3, twin[h] // 3
    same = half[h, 0] == half[twin[h], 0]
    rows = np.concatenate((a, a + t))
    cols = np.concatenate((np.where(same, b + t, b), np.where(same, b, b + t)))
    graph = sp.coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(2 * t, 2 * t))
    components, label = connected_components(graph, directed=False)
    kept, reversed_ = label[:t], label[t:]
    votes = np.bincount(kept, minlength=components)
    flip = (kept != reversed_) & ((votes[reversed_] > votes[kept])
                                  | ((votes[reversed_] == votes[kept]) & (reversed_ < kept)))
    out = np.array(triangles, dtype=np.int64)
    out[flip] = out[flip][:, ::-1]
    return out


def adjacency(faces: Faces, n: int) -> Any:
    """(n, n) symmetric 0/1 CSR matrix of vertex neighbours (joined by a face edge);
    faces in any form :func:`face_arrays` takes. Read-only: the matrix of an array of
    faces is built once and shared (see :func:`_topology`)."""
    def build() -> Any:
        half = half_edges(*face_arrays(faces))
        a = sp.coo_matrix((np.ones(len(half)), (half[:, 0], half[:, 1])), shape=(n, n)).tocsr()
        a = ((a + a.T) > 0).astype(np.float64)
        for part in (a.data, a.indices, a.indptr):
            part.flags.writeable = False
        return a
    return _topology("adjacency", faces, n, build)


def border_vertices(faces: Faces, n: int) -> Mask:
    """(n,) mask of the vertices on an open border (on an edge of a single face)."""
    def build() -> Mask:
        edges, _, count = edge_table(half_edges(*face_arrays(faces)), n)
        mask = np.zeros(n, dtype=bool)
        mask[edges[count == 1].ravel()] = True
        return mask
    return _topology("border", faces, n, build).copy()


# The topology of the last few face arrays of at most _TOPOLOGY_FACES faces (a dent
# patch's, not a whole production mesh's: those are asked for once), and its lock (pulls
# may run in threads: a batch's workers, a DCC's handlers).
_TOPOLOGY: dict[tuple[Any, ...], Any] = {}
_TOPOLOGY_SIZE = 4
_TOPOLOGY_FACES = 200_000
_TOPOLOGY_LOCK = threading.Lock()


def _topology(kind: str, faces: Faces, n: int, build: Callable[[], Any]) -> Any:
    """``build()``, kept for the faces' contents where they are an array: the dent
    pull's selection asks for the same patch's adjacency and border some 70 times while
    it sets up (0.1 s of its 0.9 s). Keyed by a hash of the array's bytes, so an array
    changed in place is built again; the oldest entry goes past :data:`_TOPOLOGY_SIZE`
    entries."""
    if not isinstance(faces, np.ndarray) or len(faces) > _TOPOLOGY_FACES:
        return build()
    key = (kind, n, faces.shape, faces.dtype.str, hashlib.blake2b(faces.tobytes()).digest())
    with _TOPOLOGY_LOCK:
        if key in _TOPOLOGY:
            return _TOPOLOGY[key]
    built = build()
    with _TOPOLOGY_LOCK:
        if len(_TOPOLOGY) >= _TOPOLOGY_SIZE:
            del _TOPOLOGY[next(iter(_TOPOLOGY))]
        return _TOPOLOGY.setdefault(key, built)


def rings(A: Any, seed: Mask, count: int) -> list[Mask]:
    """Boolean masks of the ``count`` successive vertex rings around the mask ``seed``.

    A: :func:`adjacency`. Ring 1 is every vertex next to ``seed`` and not in it, ring 2
    the next layer, and so on.
    """
    inside = seed.copy()
    out = []
    for _ in range(count):
        ring = (A @ inside.astype(np.float64) > 0) & ~inside
        out.append(ring)
        inside = inside | ring
    return out


def _check_face_sizes(counts: Ints) -> None:
    if len(counts) == 0:
        raise PaloozaError("the mesh has no faces")
    few = np.flatnonzero(counts < 3)
    if len(few):
        raise PaloozaError(f"face {few[0]} has {counts[few[0]]} corners (at least 3 needed)")


def _first(items: NDArray[Any], k: int = 5) -> str:
    return ", ".join(str(int(i)) for i in items[:k]) + (" ..." if len(items) > k else "")
