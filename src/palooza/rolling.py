"""Procedural rolling of a ball from its motion alone (the talk, section 1).

Each step from frame i-1 to frame i rolls the ball without slipping over the ground
whose normal at the contact is ``n_i``: the tangential part ``t`` of the centre's
displacement ``d = p_i - p_{i-1}`` gives the rotation axis ``n x t / |t|`` and the angle
``|t| / r_i``. The talk writes the axis as ``Vp x Vn``, which is the same rotation with
the opposite sign of angle; with ``n x t`` and a positive angle the top of the ball
moves forward, in the direction of travel. Displacement along the normal (bounces,
vertical moves) does not spin the ball.

Orientations are unit quaternions (w, x, y, z) in world space: the rotation taking the
ball's rest frame to its pose at that frame. Each step's rotation is applied in world
space after the previous orientation, ``q_i = step_i * q_{i-1}``.
"""

import numpy as np
from numpy.typing import ArrayLike

from palooza.errors import PaloozaError
from palooza.geometry import quaternion as quat
from palooza.geometry.path import check_positions

__all__ = ["Roller", "compose", "roll", "step_rotations", "steps_from"]


def _per_frame(value, n, width, name):
    """Broadcast a per-frame or constant array to (n, width) (or (n,) when width is 0)."""
    arr = np.asarray(value, dtype=float)
    shape = (n, width) if width else (n,)
    try:
        return np.broadcast_to(arr, shape)
    except ValueError:
        raise PaloozaError(f"{name} has shape {arr.shape}, expected {shape} or one value") from None


def _flags(value, n, name):
    if value is None:
        return np.ones(n, dtype=bool)
    arr = np.asarray(value, dtype=bool)
    if arr.shape != (n,):
        raise PaloozaError(f"{name} has shape {arr.shape}, expected ({n},)")
    return arr


def step_rotations(positions: ArrayLike, radius: ArrayLike, normals: ArrayLike,
                   active: ArrayLike) -> np.ndarray:
    """Per-step rolling rotations (N, 4); frame 0 and inactive steps are the identity.

    positions: (N, 3) ball centres; radius: (N,) radii, step i uses ``radius[i]``;
    normals: (N, 3) or (1, 3) unit ground normals at the contact; active: (N,) bool,
    whether step i (from frame i-1 to i) rolls. Since the normal is a unit vector and
    ``t`` is perpendicular to it, ``|n x t| = |t|``: one norm gives both axis and angle.
    """
    p = np.asarray(positions, dtype=float).T
    dx, dy, dz = np.zeros((3, p.shape[1]))
    for axis, out in enumerate((dx, dy, dz)):
        np.subtract(p[axis, 1:], p[axis, :-1], out=out[1:])
    nx, ny, nz = np.asarray(normals, dtype=float).T
    along = dx * nx + dy * ny + dz * nz
    tx, ty, tz = dx - along * nx, dy - along * ny, dz - along * nz
    length = np.sqrt(tx * tx + ty * ty + tz * tz)
    moving = active & (length > 0.0)
    moving[0] = False
    half = np.where(moving, 0.5 * length / radius, 0.0)
    scale = np.sin(half) / np.where(moving, length, 1.0)
    out = np.empty((len(length), 4))
    out[:, 0] = np.cos(half)
    out[:, 1] = (ny * tz - nz * ty) * scale
    out[:, 2] = (nz * tx - nx * tz) * scale
    out[:, 3] = (nx * ty - ny * tx) * scale
    return out


def steps_from(positions: np.ndarray, radius: np.ndarray, normals: np.ndarray,
               active: np.ndarray, k: int = 0) -> np.ndarray:
    """:func:`step_rotations` of frames k..N-1 (rows of the result), in cache-sized
    chunks; each chunk gives bit-identical rows to a single call over all frames."""
    n = len(positions)
    out = np.empty((n - k, 4))
    for lo in range(k, n, quat.CHUNK):
        hi = min(lo + quat.CHUNK, n)
        a = max(lo - 1, 0)
        nrm = normals if len(normals) == 1 else normals[a:hi]
        out[lo - k:hi - k] = step_rotations(positions[a:hi], radius[a:hi], nrm,
                                            active[a:hi])[lo - a:]
    return out


def _check_inputs(positions, radius, normals, enabled, contact, up, start):
    p = check_positions(positions)
    n = len(p)
    r = np.array(_per_frame(radius, n, 0, "radius"))
    if not np.all(np.isfinite(r) & (r > 0.0)):
        frame = int(np.argmax(~(np.isfinite(r) & (r > 0.0))))
        raise PaloozaError(f"radius must be positive and finite (got {r[frame]} at index {frame})")
    nrm = np.asarray(up if normals is None else normals, dtype=float)
    nrm = nrm.reshape(1, 3) if nrm.shape == (3,) else np.array(_per_frame(nrm, n, 3, "normals"))
    length = np.linalg.norm(nrm, axis=1)
    if not np.all(np.isfinite(length) & (length > 0.0)):
        raise PaloozaError("normals must be finite and non-zero")
    nrm = nrm / length[:, None]
    active = _flags(enabled, n, "enabled") & _flags(contact, n, "contact")
    q0 = quat.IDENTITY if start is None else np.asarray(start, dtype=float)
    if q0.shape != (4,) or not np.all(np.isfinite(q0)) or np.linalg.norm(q0) == 0.0:
        raise PaloozaError("start must be a finite, non-zero quaternion (w, x, y, z)")
    return p, r, nrm, active, quat.normalize(q0)


def roll(positions: ArrayLike, radius: ArrayLike, normals: ArrayLike | None = None,
         enabled: ArrayLike | None = None, up: ArrayLike = (0, 1, 0),
         start: ArrayLike | None = None, contact: ArrayLike | None = None) -> np.ndarray:
    """Orientation of a ball rolling without slipping along ``positions``.

    positions: (N, 3) centre per frame. radius: float or (N,) radius per frame (step i
    integrates ``|t_i| / radius[i]``, so an animated radius rolls right). normals: ground
    normal at the contact, (3,) or (N, 3); default ``up``. enabled: (N,) bool; ``enabled[i]``
    governs the step from frame i-1 to frame i: a disabled step holds the orientation, and
    rolling resumes from the held pose without a pop. contact: (N,) bool, False while the
    ball is in the air (no rolling is added on those steps). start: orientation at frame
    0, (w, x, y, z), identity by default.

    Returns (N, 4) unit quaternions (w, x, y, z), world space.
    """
    p, r, nrm, active, q0 = _check_inputs(positions, radius, normals, enabled, contact, up, start)
    return quat.chain(steps_from(p, r, nrm, active), q0)


def compose(procedural: ArrayLike, custom: ArrayLike, space: str = "local") -> np.ndarray:
    """Compose the animator's per-frame custom rotation on top of the procedural roll.

    ``space="local"`` applies ``custom`` in the ball's rolled frame (``procedural * custom``),
    ``"world"`` applies it about world axes after the roll (``custom * procedural``). The
    procedural result is not changed, so the solver can keep running underneath.
    """
    if space == "local":
        return quat.normalize(quat.multiply(procedural, custom))
    if space == "world":
        return quat.normalize(quat.multiply(custom, procedural))
    raise PaloozaError(f"space must be 'local' or 'world', not {space!r}")


class Roller:
    """A cached rolling solve for interactive scrubbing.

    After construction, ``orientation(i)`` is O(1) (one quaternion product). ``edit(k,
    positions)`` replaces the positions (and optionally radius, normals, flags) from
    frame k on and re-integrates only frames >= k. Results are bit-identical to
    :func:`roll` on the same inputs.
    """

    def __init__(self, positions: ArrayLike, radius: ArrayLike, normals: ArrayLike | None = None,
                 enabled: ArrayLike | None = None, up: ArrayLike = (0, 1, 0),
                 start: ArrayLike | None = None, contact: ArrayLike | None = None) -> None:
        p, r, nrm, _, q0 = _check_inputs(positions, radius, normals, enabled, contact, up, start)
        n = len(p)
        self._p, self._r, self._n = p.copy(), r, nrm
        self._enabled = _flags(enabled, n, "enabled").copy()
        self._contact = _flags(contact, n, "contact").copy()
        self._block = quat.block_size(n)
        self._steps = steps_from(p, r, nrm, self._active())
        self._local, self._anchors = quat.chain_blocks(self._steps, q0, self._block)

    def _active(self):
        return self._enabled & self._contact

    def __len__(self) -> int:
        return len(self._p)

    def orientation(self, i: int) -> np.ndarray:
        """Orientation (4,) at frame i."""
        return quat.resolve_one(self._local, self._anchors, self._block, i)

    def orientations(self) -> np.ndarray:
        """All orientations (N, 4), equal to :func:`roll`."""
        return quat.resolve(self._local, self._anchors, self._block)

    def edit(self, k: int, positions: ArrayLike, radius: ArrayLike | None = None,
             normals: ArrayLike | None = None, enabled: ArrayLike | None = None,
             contact: ArrayLike | None = None) -> None:
        """Replace per-frame inputs from frame k on; each argument covers frames k..N-1.

        Validation, updates and re-integration all touch only frames >= k.
        """
        positions = np.asarray(positions, dtype=float)
        n = len(self._p)
        if not 0 <= k < n:
            raise PaloozaError(f"edit frame {k} is outside 0..{n - 1}")
        tail = n - k
        if len(positions) != tail:
            raise PaloozaError(f"edit from frame {k} needs {tail} positions, got {len(positions)}")
        p, r, nrm, _, _ = _check_inputs(
            positions, self._r[k:] if radius is None else radius,
            (0.0, 1.0, 0.0) if normals is None else normals, enabled, contact, None, None,
        )
        self._p[k:], self._r[k:] = p, r
        if normals is not None:
            if len(self._n) == 1:
                self._n = np.repeat(self._n, n, axis=0)
            self._n[k:] = nrm
        if enabled is not None:
            self._enabled[k:] = enabled
        if contact is not None:
            self._contact[k:] = contact
        self._steps[k:] = steps_from(self._p, self._r, self._n, self._active(), k)
        quat.chain_blocks_from(self._steps, self._local, self._anchors, self._block, k)
