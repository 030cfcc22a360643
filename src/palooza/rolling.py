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

from palooza.errors import PaloozaError
from palooza.geometry import quaternion as quat

_MAX_BLOCK = 1024


def _block(n):
    """Scan block size: a fixed function of the frame count, shared by batch and Roller."""
    return max(1, min(_MAX_BLOCK, n))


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


def step_rotations(positions, radius, normals, active):
    """Per-step rolling rotations (N, 4); frame 0 and inactive steps are the identity.

    positions: (N, 3) ball centres; radius: (N,) radii, step i uses ``radius[i]``;
    normals: (N, 3) unit ground normals at the contact; active: (N,) bool, whether
    step i (from frame i-1 to i) rolls.
    """
    d = np.zeros_like(positions)
    d[1:] = positions[1:] - positions[:-1]
    t = d - np.einsum("ij,ij->i", d, normals)[:, None] * normals
    length = np.linalg.norm(t, axis=1)
    moving = active & (length > 0.0)
    moving[0] = False
    axis = np.cross(normals, t)
    axis_len = np.linalg.norm(axis, axis=1)
    moving &= axis_len > 0.0
    safe = np.where(moving, axis_len, 1.0)
    axis = axis / safe[:, None]
    angle = np.where(moving, length / radius, 0.0)
    return quat.from_axis_angle(axis, angle)


def _check_inputs(positions, radius, normals, enabled, contact, up, start):
    p = np.asarray(positions, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3 or len(p) == 0:
        raise PaloozaError(f"positions has shape {p.shape}, expected (N, 3) with N >= 1")
    if not np.all(np.isfinite(p)):
        frame = int(np.argmax(~np.isfinite(p).all(axis=1)))
        raise PaloozaError(f"positions are not finite at frame index {frame}")
    n = len(p)
    r = np.array(_per_frame(radius, n, 0, "radius"))
    if not np.all(np.isfinite(r) & (r > 0.0)):
        frame = int(np.argmax(~(np.isfinite(r) & (r > 0.0))))
        raise PaloozaError(f"radius must be positive and finite (got {r[frame]} at index {frame})")
    nrm = np.array(_per_frame(up if normals is None else normals, n, 3, "normals"))
    length = np.linalg.norm(nrm, axis=1)
    if not np.all(np.isfinite(length) & (length > 0.0)):
        raise PaloozaError("normals must be finite and non-zero")
    nrm /= length[:, None]
    active = _flags(enabled, n, "enabled") & _flags(contact, n, "contact")
    q0 = quat.IDENTITY if start is None else np.asarray(start, dtype=float)
    if q0.shape != (4,) or not np.all(np.isfinite(q0)) or np.linalg.norm(q0) == 0.0:
        raise PaloozaError("start must be a finite, non-zero quaternion (w, x, y, z)")
    return p, r, nrm, active, quat.normalize(q0)


def roll(positions, radius, normals=None, enabled=None, up=(0, 1, 0), start=None, contact=None):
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
    steps = step_rotations(p, r, nrm, active)
    local, anchors = quat.chain_blocks(steps, q0, _block(len(p)))
    return _resolve(local, anchors, _block(len(p)))


def _resolve(local, anchors, block):
    index = np.arange(len(local)) // block
    return quat.normalize(quat.multiply(local, anchors[index]))


def compose(procedural, custom, space="local"):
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

    def __init__(self, positions, radius, normals=None, enabled=None, up=(0, 1, 0),
                 start=None, contact=None):
        p, r, nrm, active, q0 = _check_inputs(
            positions, radius, normals, enabled, contact, up, start
        )
        n = len(p)
        # Raw inputs are kept so edits re-validate exactly as roll() would.
        self._p = p
        self._r = r
        self._n = np.array(_per_frame(up if normals is None else normals, n, 3, "normals"))
        self._enabled = _flags(enabled, n, "enabled").copy()
        self._contact = _flags(contact, n, "contact").copy()
        self._block = _block(n)
        self._steps = step_rotations(p, r, nrm, active)
        self._local, self._anchors = quat.chain_blocks(self._steps, q0, self._block)

    def __len__(self):
        return len(self._p)

    def orientation(self, i):
        """Orientation (4,) at frame i."""
        return quat.normalize(quat.multiply(self._local[i], self._anchors[i // self._block]))

    def orientations(self):
        """All orientations (N, 4), equal to :func:`roll`."""
        return _resolve(self._local, self._anchors, self._block)

    def edit(self, k, positions, radius=None, normals=None, enabled=None, contact=None):
        """Replace per-frame inputs from frame k on; each argument covers frames k..N-1."""
        n = len(self._p)
        if not 0 <= k < n:
            raise PaloozaError(f"edit frame {k} is outside 0..{n - 1}")
        p, r, nrm = np.array(self._p), np.array(self._r), np.array(self._n)
        p[k:] = positions
        if radius is not None:
            r[k:] = radius
        if normals is not None:
            nrm[k:] = normals
        if enabled is not None:
            self._enabled[k:] = enabled
        if contact is not None:
            self._contact[k:] = contact
        p, r, unit, active, _ = _check_inputs(p, r, nrm, self._enabled, self._contact, None, None)
        self._p, self._r, self._n = p, r, nrm
        lo = max(k - 1, 0)
        steps = step_rotations(p[lo:], r[lo:], unit[lo:], active[lo:])
        self._steps[k:] = steps[k - lo:]
        quat.chain_blocks_from(self._steps, self._local, self._anchors, self._block, k)
