"""Frame-change and depsgraph handlers: they write the cached solves onto the objects.

A frame change reads each solve in O(1). A depsgraph update re-integrates a ball from
the frame it was edited on (dragged at the current frame, or its keys moved), then
writes the current frame. Values are written only when they differ, so the update a
write triggers finds nothing to do.
"""

import bpy
import numpy as np
from bpy.app.handlers import persistent

from . import live


def _write(obj, attr, value):
    if not np.array_equal(np.asarray(getattr(obj, attr)), np.asarray(value, dtype=np.float32)):
        setattr(obj, attr, value)


def apply(scene, depsgraph, moved=None, rekeyed=()):
    """Write every live solve's value at the scene's current frame. ``moved``: names of
    objects updated since the last call (dragged, a property changed), None for every
    ball (a frame change: each is compared with its cache at this frame, O(1));
    ``rekeyed``: objects whose action changed (keys moved, added or removed)."""
    frame = scene.frame_current
    followers = []
    for obj in scene.objects:
        settings = obj.palooza
        if settings.role == 'BALL' and not settings.baked:
            solve = live.ball_solve(obj, scene, depsgraph)
            if obj.name in rekeyed:
                solve.resample(obj)
            elif moved is None or obj.name in moved:
                solve.follow(obj, frame)
            _write(obj, "rotation_quaternion", solve.orientation(frame))
        elif settings.role in ('CHARACTER', 'GUIDE') or settings.aim:
            followers.append(obj)
    for obj in followers:
        if obj.name in rekeyed:
            live.touch(obj.name)
        settings = obj.palooza
        _, solve = live.ball_of(obj, scene, depsgraph)
        if settings.role == 'GUIDE' and solve is not None:
            track = live.guide_track(obj, scene, depsgraph)
            _write(obj, "location", track.positions[solve.index(frame)])
            continue
        if settings.role == 'CHARACTER' and solve is not None:
            _write(obj, "location", solve.positions[solve.index(frame)]
                   + np.array(settings.offset))
        if settings.aim:
            q = live.aim_orientations(obj, scene, depsgraph)
            i = int(min(max(frame - scene.frame_start, 0), len(q) - 1))
            _write(obj, "rotation_quaternion", q[i])


@persistent
def on_frame_change(scene, depsgraph):
    apply(scene, depsgraph)


@persistent
def on_depsgraph_update(scene, depsgraph):
    moved, rekeyed = set(), set()
    for update in depsgraph.updates:
        data = update.id.original
        if isinstance(data, bpy.types.Object):
            moved.add(data.name)
        elif isinstance(data, bpy.types.Action):
            rekeyed.update(o.name for o in scene.objects if o.animation_data is not None
                           and o.animation_data.action == data)
    if moved or rekeyed:
        apply(scene, depsgraph, moved, rekeyed)


@persistent
def on_reset(*_):
    """A file load or an undo step replaces the data the caches were built from."""
    live.clear()


_HANDLERS = (
    (bpy.app.handlers.frame_change_post, on_frame_change),
    (bpy.app.handlers.depsgraph_update_post, on_depsgraph_update),
    (bpy.app.handlers.load_post, on_reset),
    (bpy.app.handlers.undo_post, on_reset),
    (bpy.app.handlers.redo_post, on_reset),
)


def register():
    for handlers, fn in _HANDLERS:
        handlers.append(fn)


def unregister():
    for handlers, fn in _HANDLERS:
        if fn in handlers:
            handlers.remove(fn)
    live.clear()
