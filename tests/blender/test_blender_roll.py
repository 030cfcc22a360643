"""Live rolling in Blender: the ball's rotation_quaternion is palooza.rolling's solve of
its keyed motion, stays in step with edits, honours its keyed switch, bakes and clears,
and undoes."""

import bpy
import numpy as np
import pytest
from mathutils import Vector
from mathutils.bvhtree import BVHTree

from palooza.rolling import compose, roll
from palooza.subdiv.mesh import Mesh

from .scenes import (
    activate,
    add_ball,
    ball_on_ground,
    curved_path,
    key_locations,
    per_frame,
    push_undo,
    rolling_ball,
    undo,
)

UP = (0.0, 0.0, 1.0)


def expected(scene, ball, radius=0.5, **options):
    """palooza.rolling.roll of the positions Blender shows on every frame, as float32."""
    positions = per_frame(scene, ball, "location")
    return roll(positions, radius, up=UP, **options).astype(np.float32).astype(float)


def test_live_rotation_equals_roll_of_the_same_motion(scene):
    ball = rolling_ball(scene)
    assert ball.rotation_mode == 'QUATERNION'
    shown = per_frame(scene, ball, "rotation_quaternion")
    np.testing.assert_allclose(shown, expected(scene, ball), rtol=0, atol=1e-9)
    assert np.ptp(shown[:, 0]) > 0.5  # it really rolls


def move_key(ball, fc):
    key = fc.keyframe_points[5]  # frame 31
    key.co.y += 1.0
    key.handle_left.y += 1.0
    key.handle_right.y += 1.0
    fc.update()


def insert_key(ball, fc):
    fc.keyframe_points.insert(40, 3.0)


def delete_key(ball, fc):
    fc.keyframe_points.remove(fc.keyframe_points[5])


@pytest.mark.parametrize("edit", [move_key, insert_key, delete_key],
                         ids=["move", "insert", "delete"])
def test_editing_keys_re_rolls_from_the_edit(scene, edit):
    ball = rolling_ball(scene)
    before = per_frame(scene, ball, "rotation_quaternion")
    scene.frame_set(50)  # an edit behind the current frame changes what it shows
    fc = ball.animation_data.action.layers[0].strips[0].channelbags[0].fcurves.find("location")
    edit(ball, fc)
    bpy.context.view_layer.update()
    after = per_frame(scene, ball, "rotation_quaternion")
    np.testing.assert_allclose(after, expected(scene, ball), rtol=0, atol=1e-9)
    changed = np.flatnonzero(np.any(after != before, axis=1))
    assert 19 <= changed[0] <= 40  # frames before the edited keys' neighbours keep theirs


def test_dragging_an_unkeyed_ball_moves_it_on_every_frame(scene):
    ball = add_ball()
    activate(ball)
    bpy.ops.palooza.roll_setup(radius=0.5)
    scene.frame_set(10)
    ball.location.x += 1.0
    bpy.context.view_layer.update()
    # unkeyed, it stands still on the new spot: it did not roll there from frame 9
    assert tuple(ball.rotation_quaternion) == (1.0, 0.0, 0.0, 0.0)
    np.testing.assert_array_equal(per_frame(scene, ball, "rotation_quaternion"),
                                  np.tile((1.0, 0.0, 0.0, 0.0), (60, 1)))


def test_drag_rotation_is_shown_before_the_frame_changes(scene):
    ball = rolling_ball(scene)
    scene.frame_set(20)
    positions = per_frame(scene, ball, "location")
    scene.frame_set(20)
    ball.location.x += 0.3
    bpy.context.view_layer.update()
    positions[19] = np.array(ball.location)
    q = roll(positions, 0.5, up=UP).astype(np.float32).astype(float)
    np.testing.assert_allclose(np.array(ball.rotation_quaternion), q[19], rtol=0, atol=1e-9)


def test_keyed_roll_switch_holds_the_rotation_and_resumes_without_a_pop(scene):
    ball = rolling_ball(scene)
    for frame, on in ((1, True), (30, False), (45, True)):
        ball.palooza_roll_enabled = on
        ball.keyframe_insert("palooza_roll_enabled", frame=frame)
    bpy.context.view_layer.update()
    enabled = np.ones(60, dtype=bool)
    enabled[29:44] = False  # frames 30..44: the steps into them are off
    shown = per_frame(scene, ball, "rotation_quaternion")
    np.testing.assert_allclose(shown, expected(scene, ball, enabled=enabled), rtol=0, atol=1e-9)
    np.testing.assert_array_equal(shown[29:44], np.repeat(shown[28:29], 15, axis=0))
    positions = per_frame(scene, ball, "location")
    step = np.linalg.norm(positions[44, :2] - positions[43, :2]) / 0.5
    turn = 2 * np.arccos(min(abs(np.dot(shown[44], shown[43])), 1.0))
    assert turn <= step + 1e-5  # resuming turns by one step's roll, no more


def test_animators_delta_rotation_composes_on_top(scene):
    ball = rolling_ball(scene)
    custom = np.array([np.cos(0.2), np.sin(0.2), 0.0, 0.0])
    ball.delta_rotation_quaternion = custom
    scene.frame_set(40)
    bpy.context.view_layer.update()
    q = np.array(ball.rotation_quaternion)
    world = np.array(ball.matrix_world.to_quaternion())
    want = compose(q[None], custom[None], space="world")[0]
    assert min(np.abs(world - want).max(), np.abs(world + want).max()) < 1e-6
    np.testing.assert_allclose(q, expected(scene, ball)[39], rtol=0, atol=1e-9)


def test_bake_keys_the_live_roll_then_clear_makes_it_live_again(scene):
    ball = rolling_ball(scene)
    live = per_frame(scene, ball, "rotation_quaternion")
    bpy.ops.palooza.roll_bake()
    assert ball.palooza.baked
    keyed = ball.animation_data.action.layers[0].strips[0].channelbags[0].fcurves
    curves = [keyed.find("rotation_quaternion", index=i) for i in range(4)]
    assert all(len(c.keyframe_points) == 60 for c in curves)
    baked = per_frame(scene, ball, "rotation_quaternion")
    signs = np.sign(np.einsum("ij,ij->i", baked, live))
    np.testing.assert_allclose(baked * signs[:, None], live, rtol=0, atol=1e-6)
    assert np.all(np.einsum("ij,ij->i", baked[1:], baked[:-1]) > 0)  # one hemisphere
    bpy.ops.palooza.roll_clear()
    assert keyed.find("rotation_quaternion") is None and not ball.palooza.baked
    np.testing.assert_array_equal(per_frame(scene, ball, "rotation_quaternion"), live)


def test_undo_of_roll_setup_leaves_an_unrolled_object(scene):
    ball = add_ball()
    frames = np.arange(1, 61, 6)
    key_locations(ball, frames, curved_path(frames))
    activate(ball)
    push_undo("before")
    bpy.ops.palooza.roll_setup(radius=0.5)
    push_undo("palooza.roll_setup")
    scene.frame_set(30)
    assert bpy.data.objects["Ball"].palooza.role == 'BALL'
    undo()
    ball = bpy.data.objects["Ball"]
    assert ball.palooza.role == 'NONE' and ball.rotation_mode == 'XYZ'
    bpy.context.scene.frame_set(40)
    assert tuple(ball.rotation_quaternion) == (1.0, 0.0, 0.0, 0.0)


def test_rolling_on_a_subdivided_ground_turns_about_its_limit_normals(scene):
    ground, ball = ball_on_ground(scene, lambda f: (-2.5 + 0.08 * f, 0.4, 1.2))
    positions = per_frame(scene, ball, "location")
    V = np.array([v.co for v in ground.data.vertices], dtype=float)
    counts = [len(p.vertices) for p in ground.data.polygons]
    indices = [i for p in ground.data.polygons for i in p.vertices]
    limit = Mesh(V, counts, indices, interpolate_boundary="edgeOnly")
    normals = limit.closest_point(positions).normal
    want = roll(positions, 0.5, normals=normals).astype(np.float32).astype(float)
    np.testing.assert_allclose(per_frame(scene, ball, "rotation_quaternion"), want,
                               rtol=0, atol=1e-9)
    # those are the normals of Blender's own subdivision surface of the ground
    ground.modifiers["Subdivision"].levels = 6
    tree = BVHTree.FromObject(ground, bpy.context.evaluated_depsgraph_get())
    blender = np.array([tree.find_nearest(Vector(p))[1] for p in positions])
    assert np.abs(np.einsum("ij,ij->i", blender, normals)).min() > 0.999
    assert np.abs(normals[:, 2]).min() < 0.95  # the bump tilts them


def test_undo_of_a_bake_removes_its_keys_and_the_roll_is_live_again(scene):
    ball = rolling_ball(scene)
    live = per_frame(scene, ball, "rotation_quaternion")
    push_undo("before")
    bpy.ops.palooza.roll_bake()
    push_undo("palooza.roll_bake")
    undo()
    ball = bpy.data.objects["Ball"]
    bag = ball.animation_data.action.layers[0].strips[0].channelbags[0]
    assert bag.fcurves.find("rotation_quaternion") is None and not ball.palooza.baked
    np.testing.assert_array_equal(per_frame(bpy.context.scene, ball, "rotation_quaternion"),
                                  live)
