"""Scene building blocks of the Blender tests (bpy is imported by conftest first)."""

import bpy
import numpy as np
from mathutils.bvhtree import BVHTree


def add_ball(radius=0.5, name="Ball"):
    bpy.ops.mesh.primitive_uv_sphere_add(radius=radius, segments=16, ring_count=8,
                                         location=(0, 0, radius))
    ball = bpy.context.active_object
    ball.name = name
    return ball


def rolling_ball(scene, radius=0.5):
    """A ball keyed along :func:`curved_path` every 6 frames, set up as a live ball."""
    ball = add_ball(radius)
    frames = np.arange(1, 61, 6)
    key_locations(ball, frames, curved_path(frames, radius))
    scene.frame_set(1)
    activate(ball)
    bpy.ops.palooza.roll_setup(radius=radius)
    return ball


def key_locations(obj, frames, positions):
    for f, p in zip(frames, positions, strict=True):
        obj.location = p
        obj.keyframe_insert("location", frame=int(f))


def curved_path(frames, radius=0.5):
    """A path that speeds up and turns: (N, 3) on the ground plane z = radius."""
    t = (np.asarray(frames, dtype=float) - frames[0]) / 10.0
    return np.column_stack((2.0 * np.sin(0.8 * t), 1.5 * t + 0.2 * t * t, np.full(len(t), radius)))


def per_frame(scene, obj, attr):
    """``obj.<attr>`` on every frame of the scene, set the way the timeline does."""
    out = []
    for f in range(scene.frame_start, scene.frame_end + 1):
        scene.frame_set(f)
        out.append(tuple(getattr(obj, attr)))
    return np.array(out)


def activate(*objects):
    """Select ``objects``, the first one active."""
    for o in bpy.context.view_layer.objects:
        o.select_set(False)
    for o in objects:
        o.select_set(True)
    bpy.context.view_layer.objects.active = objects[0]


def push_undo(message):
    """What the UNDO flag does after an operator in the UI (in background mode
    operators push no undo steps themselves)."""
    window = bpy.context.window_manager.windows[0]
    with bpy.context.temp_override(window=window, screen=window.screen):
        bpy.ops.ed.undo_push(message=message)


def undo():
    window = bpy.context.window_manager.windows[0]
    with bpy.context.temp_override(window=window, screen=window.screen):
        bpy.ops.ed.undo()


def bumpy_ground():
    """A 6 x 6 grid with a bump in the middle and a Subdivision Surface modifier."""
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=8, y_subdivisions=8, size=6)
    ground = bpy.context.active_object
    ground.name = "Ground"
    for v in ground.data.vertices:
        v.co.z = 0.8 * np.exp(-(v.co.x ** 2 + v.co.y ** 2))
    ground.modifiers.new("Subdivision", 'SUBSURF').levels = 1
    return ground


def reference_surface(ground, levels=6):
    """Blender's subdivided ground at ``levels`` (limit positions), as a BVH tree."""
    modifier = ground.modifiers["Subdivision"]
    modifier.levels, modifier.use_limit_surface = levels, True
    depsgraph = bpy.context.evaluated_depsgraph_get()
    return BVHTree.FromObject(ground, depsgraph)


def ball_on_ground(scene, path):
    """A bumpy subdivided ground and a ball keyed every 6 frames at ``path(frame)``, set
    up to roll on the ground."""
    ground = bumpy_ground()
    ball = add_ball(0.5)
    frames = np.arange(1, 61, 6)
    key_locations(ball, frames, [path(f) for f in frames])
    scene.frame_set(1)
    activate(ball)
    bpy.ops.palooza.roll_setup(radius=0.5, ground="Ground")
    return ground, ball
