"""Unit quaternions as (..., 4) arrays in (w, x, y, z) order.

Composition follows the Hamilton product; ``multiply(a, b)`` applies ``b`` first,
then ``a`` (as with rotation matrices, ``R(a) @ R(b)``).
"""

import numpy as np
from numpy.typing import ArrayLike

IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


def _product(a, b):
    """Hamilton product on component sequences ``(w, x, y, z)``; the one formula every
    product here uses, so equal inputs give bit-equal outputs in any layout."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


def multiply(a: ArrayLike, b: ArrayLike) -> np.ndarray:
    """Hamilton product ``a * b`` of broadcastable (..., 4) arrays."""
    a = np.moveaxis(np.asarray(a, dtype=float), -1, 0)
    b = np.moveaxis(np.asarray(b, dtype=float), -1, 0)
    return np.stack(_product(a, b), axis=-1)


def conjugate(q: ArrayLike) -> np.ndarray:
    """Inverse of a unit quaternion."""
    return np.asarray(q, dtype=float) * np.array([1.0, -1.0, -1.0, -1.0])


def normalize(q: ArrayLike) -> np.ndarray:
    """Scale quaternions to unit length; zero quaternions become the identity."""
    q = np.asarray(q, dtype=float)
    n = np.linalg.norm(q, axis=-1, keepdims=True)
    safe = np.where(n > 0.0, n, 1.0)
    return np.where(n > 0.0, q / safe, IDENTITY)


def from_axis_angle(axis: ArrayLike, angle: ArrayLike) -> np.ndarray:
    """Rotation of ``angle`` radians about the unit ``axis`` (right-hand rule).

    axis: (..., 3) unit vectors; angle: (...) radians. A zero axis gives the identity.
    """
    half = 0.5 * np.asarray(angle, dtype=float)
    axis = np.asarray(axis, dtype=float)
    return np.concatenate((np.cos(half)[..., None], np.sin(half)[..., None] * axis), axis=-1)


def rotate(q: ArrayLike, v: ArrayLike) -> np.ndarray:
    """Rotate (..., 3) vectors ``v`` by unit quaternions ``q`` (broadcast)."""
    q = np.asarray(q, dtype=float)
    v = np.asarray(v, dtype=float)
    w = q[..., :1]
    u = q[..., 1:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def between(a: ArrayLike, b: ArrayLike) -> np.ndarray:
    """Shortest rotation taking unit vector ``a`` onto unit vector ``b``.

    Opposite vectors rotate by pi about any axis perpendicular to ``a``.
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    a, b = np.broadcast_arrays(a, b)
    w = 1.0 + np.einsum("...i,...i->...", a, b)
    xyz = np.cross(a, b)
    opposite = w < 1e-12
    if np.any(opposite):
        perp = np.cross(a, np.array([1.0, 0.0, 0.0]))
        weak = np.linalg.norm(perp, axis=-1) < 1e-6
        perp = np.where(weak[..., None], np.cross(a, np.array([0.0, 0.0, 1.0])), perp)
        xyz = np.where(opposite[..., None], perp, xyz)
        w = np.where(opposite, 0.0, w)
    return normalize(np.concatenate((w[..., None], xyz), axis=-1))


def to_matrix(q: ArrayLike) -> np.ndarray:
    """(..., 3, 3) rotation matrices of unit quaternions (column vectors: ``R @ v``)."""
    w, x, y, z = np.moveaxis(np.asarray(q, dtype=float), -1, 0)
    return np.stack(
        (
            np.stack((1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)), -1),
            np.stack((2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)), -1),
            np.stack((2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)), -1),
        ),
        axis=-2,
    )


def from_matrix(m: ArrayLike) -> np.ndarray:
    """Unit quaternion of a (3, 3) column-vector rotation matrix (Shepperd's method)."""
    m = np.asarray(m, dtype=float)
    trace = np.trace(m)
    diag = np.diag(m)
    k = int(np.argmax(np.r_[trace, diag]))
    if k == 0:
        s = 2.0 * np.sqrt(1.0 + trace)
        q = np.array([0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s,
                      (m[1, 0] - m[0, 1]) / s])
    else:
        i = k - 1
        j, h = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + m[i, i] - m[j, j] - m[h, h])
        q = np.empty(4)
        q[0] = (m[h, j] - m[j, h]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (m[j, i] + m[i, j]) / s
        q[1 + h] = (m[h, i] + m[i, h]) / s
    return normalize(q if q[0] >= 0 else -q)


def angle(q: ArrayLike) -> np.ndarray:
    """Rotation angle in [0, pi] of unit quaternions."""
    q = np.asarray(q, dtype=float)
    return 2.0 * np.arctan2(np.linalg.norm(q[..., 1:], axis=-1), np.abs(q[..., 0]))


MAX_BLOCK = 1024


def block_size(n: int) -> int:
    """Scan block size for n frames: a fixed function of n, so every solve of the same
    length associates its products identically."""
    return max(1, min(MAX_BLOCK, int(np.ceil(np.sqrt(n)))))


def chain(steps: ArrayLike, start: ArrayLike = IDENTITY) -> np.ndarray:
    """Orientations (N, 4) from world-space per-step rotations: ``q_i = steps[i] * q_{i-1}``,
    ``q_0 = steps[0] * start``."""
    steps = np.asarray(steps, dtype=float)
    block = block_size(len(steps))
    local, anchors = chain_blocks(steps, start, block)
    return resolve(local, anchors, block)


def chain_blocks(steps: ArrayLike, start: ArrayLike, block: int
                 ) -> tuple[np.ndarray, np.ndarray]:
    """World-space running product of per-step rotations, vectorised in blocks.

    Returns ``(local, anchors)``. ``local`` is (4, N), component-major: column i is the
    product ``steps[i] * ... * steps[b * block]`` inside frame i's block b (each new step
    applied after, i.e. on the left of, the earlier ones). ``anchors`` (nblocks, 4) holds
    the orientation entering each block (``start`` for block 0); frame i is
    ``local[:, i] * anchors[i // block]`` (see :func:`resolve`).

    The scan runs sequentially over the ``block`` steps of a block, vectorised across
    all blocks, then over the few block anchors: O(N) work in about ``block + N / block``
    numpy calls instead of N. The association order is fixed by the block layout, so
    recomputing a tail (:func:`chain_blocks_from`) gives bit-identical results.
    """
    steps = np.asarray(steps, dtype=float)
    n = len(steps)
    nblocks = -(-n // block)
    padded = np.tile(IDENTITY, (nblocks * block, 1))
    padded[:n] = steps
    # (4, block, nblocks): row j of every block is contiguous for the sequential sweep.
    grid = np.ascontiguousarray(padded.reshape(nblocks, block, 4).transpose(2, 1, 0))
    for j in range(1, block):
        grid[:, j] = _product(grid[:, j], grid[:, j - 1])
    local = np.ascontiguousarray(grid.transpose(0, 2, 1).reshape(4, -1)[:, :n])
    anchors = np.empty((nblocks, 4))
    anchors[0] = normalize(start)
    _chain_anchors(local, anchors, block, 0)
    return local, anchors


def _chain_anchors(local, anchors, block, first):
    """Orientation entering each block after ``first``: the previous block's last frame."""
    n = local.shape[1]
    for b in range(first + 1, len(anchors)):
        end = local[:, min(b * block - 1, n - 1)]
        anchors[b] = _unit(np.array(_product(end, anchors[b - 1])))


def _unit(q):
    """Normalise a component-major (4, ...) product of unit quaternions."""
    return q / np.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])


CHUNK = 1 << 15


def resolve(local: np.ndarray, anchors: np.ndarray, block: int) -> np.ndarray:
    """(N, 4) orientations of :func:`chain_blocks` output.

    Works through cache-sized chunks of whole blocks: on large inputs, temporaries the
    size of the whole array cost more in page faults than the arithmetic itself.
    """
    n = local.shape[1]
    out = np.empty((n, 4))
    step = max(1, CHUNK // block) * block
    for lo in range(0, n, step):
        hi = min(lo + step, n)
        entering = np.repeat(anchors[lo // block:-(-hi // block)].T, block, axis=1)
        out[lo:hi] = _unit(np.array(_product(local[:, lo:hi], entering[:, : hi - lo]))).T
    return out


def resolve_one(local: np.ndarray, anchors: np.ndarray, block: int, i: int) -> np.ndarray:
    """Orientation (4,) of frame i of :func:`chain_blocks` output, in O(1)."""
    return _unit(np.array(_product(local[:, i], anchors[i // block])))


def chain_blocks_from(steps: np.ndarray, local: np.ndarray, anchors: np.ndarray, block: int,
                      k: int) -> tuple[np.ndarray, np.ndarray]:
    """Recompute :func:`chain_blocks` results in place for frames >= k after ``steps`` changed.

    Work is proportional to the frames from k on; results are bit-identical to a full
    :func:`chain_blocks` of the new ``steps``.
    """
    n = len(steps)
    b0 = k // block
    stop = min((b0 + 1) * block, n)
    # Finish frame k's own block sequentially from its unchanged frames.
    if k == b0 * block:
        local[:, k] = steps[k]
    for i in range(max(k, b0 * block + 1), stop):
        local[:, i] = _product(steps[i], local[:, i - 1])
    if stop < n:
        local[:, stop:] = chain_blocks(steps[stop:], IDENTITY, block)[0]
    _chain_anchors(local, anchors, block, b0)
    return local, anchors
