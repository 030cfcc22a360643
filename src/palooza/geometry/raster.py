"""A software rasteriser on plain arrays: pinhole projection and a z-buffer over triangles.

What ``palooza render`` draws its contact sheets with, on machines with no GPU: every
triangle is expanded into the pixel centres of its screen bounding box at once (numpy,
no per-triangle loop), tested with edge functions, and the nearest fragment per pixel
wins (perspective-correct depth, Pineda 1988; Heckbert and Moreton 1991).
"""

import numpy as np
from numpy.typing import ArrayLike

MAX_FRAGMENTS = 1 << 21  # candidate pixels expanded per batch: bounds the memory used


def look_at(eye: ArrayLike, target: ArrayLike, up: ArrayLike) -> np.ndarray:
    """(4, 4) camera-to-world matrix (USD row-vector convention, ``p @ M``) of a camera at
    ``eye`` looking at ``target``, its image's vertical towards ``up``; like a USD camera
    it looks down its local -Z with +Y up."""
    eye, target, up = (np.asarray(a, dtype=float) for a in (eye, target, up))
    back = eye - target
    back /= np.linalg.norm(back)
    right = np.cross(up, back)
    right /= np.linalg.norm(right)
    m = np.eye(4)
    m[0, :3], m[1, :3], m[2, :3], m[3, :3] = right, np.cross(back, right), back, eye
    return m


def project(points: np.ndarray, camera_to_world: np.ndarray, tan_half_width: float, width: float,
            height: float) -> tuple[np.ndarray, np.ndarray]:
    """Pixel coordinates and depth of world ``points`` (n, 3) seen by a pinhole camera.

    ``tan_half_width`` is the tangent of half the horizontal field of view; pixels are
    square. Returns ``(xy (n, 2), depth (n,))``: x to the right and y down from the
    top-left corner (pixel centres at half-integers), depth the distance along the view
    direction (not positive behind the camera).
    """
    m = np.linalg.inv(camera_to_world)
    cam = points @ m[:3, :3] + m[3, :3]
    depth = -cam[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = (0.5 * width / tan_half_width) / depth
    xy = np.stack((0.5 * width + cam[:, 0] * scale, 0.5 * height - cam[:, 1] * scale), axis=1)
    return xy, depth


def rasterize(xy: np.ndarray, depth: np.ndarray, triangles: ArrayLike, width: int, height: int,
              near: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
    """Nearest triangle at each pixel centre, both windings drawn.

    xy, depth: projected vertices (see :func:`project`); triangles: (m, 3) indices.
    Triangles with a vertex nearer than ``near`` are dropped (no clipping). Returns
    ``(ids (height, width), inverse_depth (height, width))``: the triangle covering
    each pixel, -1 where none does, and 1 / depth there (0 where empty), interpolated
    perspective-correctly, so larger is nearer.
    """
    triangles = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    ids = np.full(width * height, -1, dtype=np.int64)
    best = np.zeros(width * height)
    p, z = xy[triangles], depth[triangles]
    with np.errstate(invalid="ignore"):
        ok = (z > near).all(axis=1) & np.isfinite(p).all(axis=(1, 2))
    lo = np.ceil(np.nanmin(p, axis=1) - 0.5)
    hi = np.floor(np.nanmax(p, axis=1) - 0.5)
    lo = np.clip(np.nan_to_num(lo), 0, [width - 1, height - 1]).astype(np.int64)
    hi = np.clip(np.nan_to_num(hi, nan=-1), -1, [width - 1, height - 1]).astype(np.int64)
    span = hi - lo + 1
    area = ((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
            - (p[:, 2, 0] - p[:, 0, 0]) * (p[:, 1, 1] - p[:, 0, 1]))
    ok &= (span > 0).all(axis=1) & (np.abs(area) > 1e-12)
    todo = np.flatnonzero(ok)
    counts = span[todo, 0] * span[todo, 1]
    ends = np.cumsum(counts)
    start = 0
    while start < len(todo):
        stop = max(start + 1, int(np.searchsorted(ends, ends[start] - counts[start]
                                                  + MAX_FRAGMENTS, side="right")))
        _fill(todo[start:stop], counts[start:stop], p, z, lo, span, area, width, ids, best)
        start = stop
    return ids.reshape(height, width), best.reshape(height, width)


def _fill(tris, counts, p, z, lo, span, area, width, ids, best):
    """Rasterise the triangles ``tris`` into ``ids``/``best`` (flat buffers)."""
    t = np.repeat(tris, counts)
    k = np.arange(len(t)) - np.repeat(np.cumsum(counts) - counts, counts)
    nx = span[t, 0]
    px = lo[t, 0] + k % nx
    py = lo[t, 1] + k // nx
    cx, cy = px + 0.5, py + 0.5
    v = p[t]
    inv_area = 1.0 / area[t]
    # Barycentric weights from edge functions, normalised by the signed area: all are
    # >= 0 inside for either winding.
    w0 = ((v[:, 1, 0] - cx) * (v[:, 2, 1] - cy) - (v[:, 2, 0] - cx) * (v[:, 1, 1] - cy)) * inv_area
    w1 = ((v[:, 2, 0] - cx) * (v[:, 0, 1] - cy) - (v[:, 0, 0] - cx) * (v[:, 2, 1] - cy)) * inv_area
    w2 = 1.0 - w0 - w1
    inside = (w0 >= 0) & (w1 >= 0) & (w2 >= 0)
    t, w0, w1, w2 = t[inside], w0[inside], w1[inside], w2[inside]
    pix = (py * width + px)[inside]
    inv_z = w0 / z[t, 0] + w1 / z[t, 1] + w2 / z[t, 2]
    # One sort by pixel, nearest first: the fraction in [0, 1) ranks the depths within a
    # pixel (a float64 keeps 30 bits for it beside 2**22 pixels).
    rank = 1.0 - inv_z / (inv_z.max() * (1 + 1e-9)) if len(inv_z) else inv_z
    order = np.argsort(pix + rank)
    pix, inv_z, t = pix[order], inv_z[order], t[order]
    first = np.ones(len(pix), dtype=bool)
    first[1:] = pix[1:] != pix[:-1]
    pix, inv_z, t = pix[first], inv_z[first], t[first]
    nearer = inv_z > best[pix]
    best[pix[nearer]] = inv_z[nearer]
    ids[pix[nearer]] = t[nearer]


def face_normals(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """(m, 3) unit normals of triangles (right-hand rule on their vertex order)."""
    a, b, c = (points[triangles[:, i]] for i in range(3))
    n = np.cross(b - a, c - a)
    length = np.linalg.norm(n, axis=1, keepdims=True)
    return n / np.where(length > 0, length, 1.0)
