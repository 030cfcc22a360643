"""The hamster-ball rig, aiming, the linked walk cycle and retime in Blender: each
equals palooza's Python API on the same motion, and the walk's feet stay planted."""

import bpy
import numpy as np

from palooza import rig
from palooza.cycle import cycle_frames
from palooza.orient import aim
from palooza.rolling import roll
from palooza.walkcycle import feet, stance_slide

from .scenes import activate, curved_path, key_locations, per_frame, rolling_ball

UP = (0.0, 0.0, 1.0)
FORWARD = (0.0, -1.0, 0.0)
DUTY = 0.625  # stance ends on a whole cycle frame, where the walk action has a key


def empty(name, location):
    bpy.ops.object.empty_add(location=location)
    obj = bpy.context.active_object
    obj.name = name
    return obj


def test_character_follows_the_ball_and_guides_roll_or_slide_as_keyed(scene):
    ball = rolling_ball(scene)
    character = empty("Rhino", (0.0, 0.0, 0.6))
    foot = empty("LeftFoot", (0.1, -0.1, 0.1))
    foot.palooza_guide_rolls = True
    foot.keyframe_insert("palooza_guide_rolls", frame=1)
    foot.palooza_guide_rolls = False
    foot.keyframe_insert("palooza_guide_rolls", frame=25)
    activate(character, ball, foot)
    bpy.ops.palooza.rig_setup(thickness=0.02)
    centres = per_frame(scene, ball, "location")
    q = roll(centres, 0.5, up=UP)
    np.testing.assert_allclose(per_frame(scene, character, "location"),
                               centres + (0.0, 0.0, 0.6 - 0.5), atol=1e-6)
    assert np.all(per_frame(scene, character, "rotation_euler") == 0.0)  # does not roll
    rolls = np.arange(1, 61) < 25
    start = np.array([0.1, -0.1, 0.1 - 0.5]) / np.linalg.norm([0.1, -0.1, -0.4])
    track = rig.guide(start, centres, q, rig.inner_radius(0.5, 0.02), rolls, up=UP,
                      forward=FORWARD)
    shown = per_frame(scene, foot, "location")
    np.testing.assert_allclose(shown, track.positions, atol=1e-5)
    np.testing.assert_allclose(np.linalg.norm(shown - centres, axis=1), 0.48, atol=1e-5)
    # rolling, it turns with the ball; sliding, it keeps its place in character space
    assert np.ptp(shown[:24] - centres[:24], axis=0).max() > 0.1
    np.testing.assert_allclose(shown[25:] - centres[25:], np.repeat(
        shown[24:25] - centres[24:25], 35, axis=0), atol=1e-5)


def test_aim_faces_along_the_motion_live_and_baked(scene):
    character = empty("Rhino", (0, 0, 0))
    frames = np.arange(1, 61, 6)
    key_locations(character, frames, curved_path(frames, 0.0))
    scene.frame_set(1)
    activate(character)
    bpy.ops.palooza.aim_setup(forward='-Y')
    positions = per_frame(scene, character, "location")
    want = aim(positions, normals=UP, forward=FORWARD, up=UP).astype(np.float32)
    shown = per_frame(scene, character, "rotation_quaternion")
    np.testing.assert_allclose(shown, want, rtol=0, atol=1e-9)
    bpy.ops.palooza.aim_setup(forward='-Y', bake=True)
    assert not character.palooza.aim
    baked = per_frame(scene, character, "rotation_quaternion")
    signs = np.sign(np.einsum("ij,ij->i", baked, want))
    np.testing.assert_allclose(baked * signs[:, None], want, atol=1e-6)


def walking_rig(cycle_length, stride):
    """An armature with foot bones keyed through one cycle of palooza.walkcycle.feet,
    in the armature's frame (forward +X)."""
    bpy.ops.object.armature_add(location=(0, 0, 0))
    arm = bpy.context.active_object
    bpy.ops.object.mode_set(mode='EDIT')
    bones = arm.data.edit_bones
    bones.remove(bones[0])
    for name in ("foot.L", "foot.R"):
        b = bones.new(name)
        b.head, b.tail = (0, 0, 0), (0, 0.1, 0)
    bpy.ops.object.mode_set(mode='OBJECT')
    phase = np.arange(cycle_length + 1, dtype=float)
    local, _ = feet(phase, stride, cycle_length, duty=DUTY, forward=(1, 0, 0), up=UP)
    walk = bpy.data.actions.new("Walk")
    arm.animation_data_create().action = walk
    for side, name in enumerate(("foot.L", "foot.R")):
        bone = arm.pose.bones[name]
        for f, p in zip(phase, local[:, side], strict=True):
            bone.location = p
            bone.keyframe_insert("location", frame=f)
    for fc in arm.animation_data.action.layers[0].strips[0].channelbags[0].fcurves:
        for k in fc.keyframe_points:
            k.interpolation = 'LINEAR'
    arm.animation_data.action = None
    return arm, walk


def walk(scene, path, aimed):
    """Link the walk cycle to an armature keyed along ``path`` (60 frames); returns its
    strip times, the cycle phase the API gives for the path, and world feet per frame."""
    stride, cycle_length = 1.2, 24
    arm, action = walking_rig(cycle_length, stride)
    frames = np.arange(1, 61)
    key_locations(arm, frames, path)
    scene.frame_set(1)
    activate(arm)
    if aimed:
        bpy.ops.palooza.aim_setup(forward='X')
    bpy.ops.palooza.cycle_link(action="Walk", stride=stride)
    strip = arm.animation_data.nla_tracks["palooza walk"].strips[0]
    assert strip.use_animated_time and strip.action == action
    phase = cycle_frames(path, stride, cycle_length, normals=UP, wrap=False)
    times, world = [], np.empty((60, 2, 3))
    for i, f in enumerate(frames):
        scene.frame_set(int(f))
        bpy.context.view_layer.update()  # the aim written by the frame handler
        times.append(strip.strip_time)
        for side, name in enumerate(("foot.L", "foot.R")):
            world[i, side] = arm.matrix_world @ arm.pose.bones[name].head
    _, step = feet(phase, stride, cycle_length, duty=DUTY, forward=(1, 0, 0), up=UP)
    assert (step >= 0).sum() > 60  # stances are measured
    return np.array(times), phase, stance_slide(world, step)


def test_walk_strip_time_follows_distance_so_feet_do_not_slide(scene):
    t = np.arange(60.0)
    x = 0.5 * 0.002 * t ** 2 + 0.01 * t  # straight, accelerating
    times, phase, slide = walk(scene, np.column_stack((x, 0 * x, 0 * x)), aimed=False)
    np.testing.assert_allclose(times, phase, atol=1e-4)
    assert slide < 0.01 * 1.2


def test_walk_on_a_curve_keeps_the_feet_planted_when_aimed(scene):
    radius = 7 * 1.2  # seven strides
    angle = 0.05 * np.arange(60.0) / radius  # 0.05 per frame: the natural speed
    path = np.column_stack((radius * np.sin(angle), radius * (1 - np.cos(angle)), 0 * angle))
    times, phase, slide = walk(scene, path, aimed=True)
    np.testing.assert_allclose(times, phase, atol=1e-4)
    assert slide < 0.01 * 1.2


def test_retime_moves_a_blocking_path_at_the_cycles_speed(scene):
    obj = empty("Rhino", (0, 0, 0))
    key_locations(obj, (1, 20, 40), ((0, 0, 0), (3, 0, 0), (3, 4, 0)))
    activate(obj)
    bpy.ops.palooza.retime(stride=1.2, cycle_length=24)
    fc = [c for c in obj.animation_data.action.layers[0].strips[0].channelbags[0].fcurves
          if c.data_path == "location"]
    last = int(fc[0].keyframe_points[-1].co.x)
    scene.frame_end = last
    path = per_frame(scene, obj, "location")
    speed = np.linalg.norm(np.diff(path, axis=0), axis=1)
    np.testing.assert_allclose(np.median(speed), 1.2 / 24, rtol=0.01)
    np.testing.assert_allclose(path[-1], (3, 4, 0), atol=1e-4)
    assert last > 40  # 7 units at 0.05 per frame: longer than the 39-frame blocking
