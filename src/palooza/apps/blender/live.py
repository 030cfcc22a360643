"""The live solves behind the viewport: one cached :class:`palooza.rolling.Roller` per
ball, and the rig guides and aims derived from it, kept in step with the animation.

An edit at frame k (a dragged ball, a moved key) re-integrates frames >= k only; a
frame change reads the cache in O(1). Caches live in this module, not in the .blend:
they are rebuilt on demand after a file load or an undo.
"""

import numpy as np

from palooza import rig
from palooza.rolling import Roller, roll

from . import scene as bscene
from .ground import GroundSurface

_balls = {}    # ball name -> BallSolve
_derived = {}  # (kind, object name) -> (ball version key, per-frame array or track)


def clear():
    """Forget every cached solve (file loaded, undo, settings changed)."""
    _balls.clear()
    _derived.clear()


def forget(name):
    """Drop a ball's solve (its settings changed)."""
    _balls.pop(name, None)


class BallSolve:
    """A live ball's per-frame inputs (sampled from its F-curves) and its Roller.

    An edit from frame k updates the inputs at once and defers the re-integration of
    frames >= k until a frame other than k is read: while the ball is dragged on the
    current frame k, its rotation there is the one step from frame k-1's (unchanged)
    orientation, so a drag costs O(1) per update, not O(N - k).
    """

    def __init__(self, obj, scene, depsgraph):
        settings = obj.palooza
        self.frames = bscene.frame_range(scene)
        self.start = int(self.frames[0])
        self.radius = settings.radius
        self.ground = (GroundSurface(settings.ground, depsgraph)
                       if settings.ground is not None else None)
        self.positions = bscene.sample(obj, "location", self.frames)
        self.enabled = bscene.sample(obj, "palooza_roll_enabled", self.frames, 0) > 0.5
        self._keys = self._keys_of(obj)
        self.normals = self._normals(self.positions)
        self.roller = Roller(self.positions, self.radius, normals=self.normals,
                             enabled=self.enabled, up=bscene.UP)
        self.version = 0
        self._pending = None  # first frame index whose orientation is out of date

    def _normals(self, positions):
        if self.ground is None:
            return None
        return self.ground.closest(positions)[1]

    def index(self, frame):
        return int(min(max(frame - self.start, 0), len(self.frames) - 1))

    def orientation(self, frame):
        """Orientation (4,) at ``frame``; the first frame's is the start whatever the edit."""
        i = self.index(frame)
        if self._pending is not None and i >= self._pending and i > 0:
            if i != self._pending:
                self._integrate()
            else:
                two = slice(i - 1, i + 1)
                return roll(self.positions[two], self.radius,
                            normals=None if self.normals is None else self.normals[two],
                            enabled=self.enabled[two], up=bscene.UP,
                            start=self.roller.orientation(i - 1))[1]
        return self.roller.orientation(i)

    def orientations(self):
        self._integrate()
        return self.roller.orientations()

    def _integrate(self):
        """Re-integrate the frames an edit left out of date."""
        k = self._pending
        if k is not None:
            normals = None if self.normals is None else self.normals[k:]
            self.roller.edit(k, self.positions[k:], normals=normals, enabled=self.enabled[k:])
            self._pending = None

    def _edit(self, k, positions, enabled):
        """Take new inputs for frames >= k; only rows that changed are re-queried on
        the ground, and only frames >= k will be re-integrated."""
        if self._pending is not None and self._pending < k:
            self._integrate()
        moved = np.any(positions != self.positions[k:], axis=1)
        self.positions[k:] = positions
        self.enabled[k:] = enabled
        if self.ground is not None and moved.any():
            self.normals[k:][moved] = self.ground.closest(positions[moved])[1]
        self._pending = k
        self.version += 1

    def follow(self, obj, frame):
        """The ball as it is now at ``frame`` (dragged, or its switch toggled): edits
        from that frame when it differs from the cache. Returns whether it did."""
        i = self.index(frame)
        if bool(obj.palooza_roll_enabled) != self.enabled[i]:
            self.resample(obj)
            return True
        p = bscene.location(obj)
        if np.array_equal(p, self.positions[i]):
            return False
        # An animated component changes on this frame only; a static one on all.
        static = np.array([table is None for table, *_ in self._keys[:3]])
        k = 0 if static[p != self.positions[i]].any() else i
        positions = self.positions[k:].copy()
        positions[:, static] = p[static]
        positions[i - k] = p
        self._edit(k, positions, self.enabled[k:])
        return True

    @staticmethod
    def _keys_of(obj):
        return bscene.keys(obj, "location") + bscene.keys(obj, "palooza_roll_enabled", 0)

    def resample(self, obj):
        """Re-read the F-curves (a key moved, added or removed) between the keys around
        the change; edits from the first frame that changed."""
        keys = self._keys_of(obj)
        lo, hi = bscene.changed_span(self._keys, keys)
        self._keys = keys
        span = (self.frames >= lo) & (self.frames <= hi)
        if not span.any():
            return
        positions, enabled = self.positions.copy(), self.enabled.copy()
        positions[span] = bscene.sample(obj, "location", self.frames[span])
        enabled[span] = bscene.sample(obj, "palooza_roll_enabled", self.frames[span], 0) > 0.5
        changed = np.any(positions != self.positions, axis=1) | (enabled != self.enabled)
        if changed.any():
            k = int(np.argmax(changed))
            self._edit(k, positions[k:], enabled[k:])


def ball_solve(obj, scene, depsgraph):
    """The cached solve of a ball object, built on first use."""
    solve = _balls.get(obj.name)
    if solve is None:
        solve = _balls[obj.name] = BallSolve(obj, scene, depsgraph)
    return solve


def _derived_value(kind, obj, key, build):
    """A per-object result cached until ``key`` (its ball's edit count) changes or
    :func:`touch` drops it (its own animation changed)."""
    cached = _derived.get((kind, obj.name))
    if cached is None or cached[0] != key:
        cached = _derived[(kind, obj.name)] = (key, build())
    return cached[1]


def touch(name):
    """Drop what is derived from an object's own animation (it was edited)."""
    for key in [k for k in _derived if k[1] == name]:
        del _derived[key]


def ball_of(obj, scene, depsgraph):
    """(ball, its solve) of a character or guide, (None, None) when it has no live ball."""
    ball = obj.palooza.ball
    if ball is not None and ball.palooza.role == 'BALL':
        return ball, ball_solve(ball, scene, depsgraph)
    return None, None


def follower_positions(obj, scene, depsgraph):
    """(N, 3) world path of a character: its ball's centres plus its offset when it
    follows one (:func:`palooza.rig.follow`), else its own location channels."""
    _, solve = ball_of(obj, scene, depsgraph)
    if solve is not None:
        return rig.follow(solve.positions, np.array(obj.palooza.offset))
    return bscene.sample(obj, "location", bscene.frame_range(scene))


def _key(solve):
    return None if solve is None else (id(solve), solve.version)


def guide_track(obj, scene, depsgraph):
    """The :class:`palooza.rig.GuideTrack` of a guide object, cached per ball edit."""
    ball, solve = ball_of(obj, scene, depsgraph)

    def build():
        rolls = bscene.sample(obj, "palooza_guide_rolls", solve.frames, 0) > 0.5
        shell = rig.inner_radius(solve.radius, ball.palooza.thickness)
        return rig.guide(np.array(obj.palooza.direction), solve.positions,
                         solve.orientations(), shell, rolls, up=bscene.UP,
                         forward=bscene.FORWARD)

    return _derived_value("guide", obj, _key(solve), build)


def aim_orientations(obj, scene, depsgraph):
    """(N, 4) orientations of a character aimed along its path, up the ground normal
    under its ball when it follows one (:func:`palooza.orient.aim`)."""
    _, solve = ball_of(obj, scene, depsgraph)

    def build():
        from palooza.orient import aim  # scipy loads on first use, not at Blender's start

        normals = bscene.UP if solve is None or solve.normals is None else solve.normals
        return aim(follower_positions(obj, scene, depsgraph), normals=normals,
                   forward=tuple(obj.palooza.forward_vector), up=bscene.UP)

    return _derived_value("aim", obj, _key(solve), build)
