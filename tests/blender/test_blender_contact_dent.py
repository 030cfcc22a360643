"""Ground contact on a subdivided ground's limit surface and dent pulling on a vertex
group, in Blender; Blender's own Subdivision Surface (at a high level) is the reference
for the limit surface."""

import bpy
import numpy as np
import pytest
from mathutils import Vector
from mathutils.bvhtree import BVHTree

from palooza.dent import pull

from .scenes import activate, ball_on_ground, bumpy_ground, per_frame, reference_surface


def test_snap_puts_the_ball_one_radius_from_the_limit_surface(scene):
    ground, ball = ball_on_ground(scene, lambda f: (-2.5 + 0.1 * f, 0.3, 2.0))
    bpy.ops.palooza.snap_to_ground()
    centres = per_frame(scene, ball, "location")
    tree = reference_surface(ground)
    gap = np.array([tree.find_nearest(Vector(c))[3] for c in centres])
    np.testing.assert_allclose(gap, 0.5, atol=1e-3)
    cage = BVHTree.FromPolygons([v.co for v in ground.data.vertices],
                                [p.vertices for p in ground.data.polygons])
    cage_gap = np.array([cage.find_nearest(Vector(c))[3] for c in centres])
    assert np.abs(cage_gap - 0.5).max() > 0.01  # the stand-in would have been wrong


def test_float_report_gives_the_stand_ins_largest_height_over_the_limit(scene):
    ground = bumpy_ground()
    activate(ground)
    bpy.ops.palooza.float_report()
    report = scene.palooza
    tree = reference_surface(ground)
    top = np.array(report.float_where)
    distance = tree.find_nearest(Vector(top))[3]
    assert report.float_max > 0.01
    np.testing.assert_allclose(report.float_max, distance, atol=1e-3)
    highest = max(ground.data.vertices, key=lambda v: v.co.z)
    np.testing.assert_allclose(top, highest.co, atol=1e-6)  # the bump's top floats most
    assert report.float_min < 0.0  # the hollow around the bump sinks
    assert "palooza_float" in ground.data.color_attributes


def test_fully_creased_ground_with_corners_kept_has_its_polygons_as_limit_surface(scene):
    ground = bumpy_ground()
    ground.modifiers["Subdivision"].boundary_smooth = 'PRESERVE_CORNERS'
    crease = ground.data.attributes.new("crease_edge", 'FLOAT', 'EDGE')
    crease.data.foreach_set("value", [1.0] * len(ground.data.edges))
    activate(ground)
    bpy.ops.palooza.float_report()
    assert abs(scene.palooza.float_max) < 1e-6 and abs(scene.palooza.float_min) < 1e-6
    ground.modifiers["Subdivision"].boundary_smooth = 'ALL'  # corners rounded: they sink
    bpy.ops.palooza.float_report()
    assert scene.palooza.float_min < -0.1


def dented_sphere():
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=4, radius=1.0)
    obj = bpy.context.active_object
    V = np.array([v.co for v in obj.data.vertices])
    angle = np.arccos(np.clip(V[:, 2], -1, 1))
    depth = 0.15 * np.exp(-(angle / 0.25) ** 2)
    for v, d in zip(obj.data.vertices, depth, strict=True):
        v.co = v.co * (1.0 - d)
    group = obj.vertex_groups.new(name="dent")
    group.add([int(i) for i in np.flatnonzero(angle < 0.7)], 1.0, 'REPLACE')
    return obj, angle < 0.7


def faces(obj):
    return [list(p.vertices) for p in obj.data.polygons]


def radial_error(V, region):
    return np.abs(np.linalg.norm(V, axis=1) - 1.0)[region].max()


def test_dent_shape_key_removes_the_dent_on_the_vertex_group(scene):
    obj, region = dented_sphere()
    before = np.array([v.co for v in obj.data.vertices])
    activate(obj)
    bpy.ops.palooza.dent_pull(vertex_group="dent")
    key = obj.data.shape_keys.key_blocks["palooza_dent"]
    assert key.value == 1.0 and key.relative_key.name == "Basis"
    after = np.array([p.co for p in key.data])
    np.testing.assert_allclose(after, pull(before, faces(obj), region), atol=1e-6)
    assert radial_error(before, region) > 0.1
    assert radial_error(after, region) < 0.25 * radial_error(before, region)
    np.testing.assert_array_equal(after[~region], before[~region])


def test_dent_method_choice_reaches_palooza_dent(scene):
    obj, region = dented_sphere()
    before = np.array([v.co for v in obj.data.vertices])
    activate(obj)
    bpy.ops.palooza.dent_pull(vertex_group="dent", method="geodesic")  # potpourri3d's wheel
    after = np.array([p.co for p in obj.data.shape_keys.key_blocks["palooza_dent"].data])
    np.testing.assert_allclose(after, pull(before, faces(obj), region, method="geodesic"),
                               atol=1e-6)
    assert np.abs(after - pull(before, faces(obj), region)).max() > 1e-3  # not the default


def test_dent_pulled_on_every_frame_of_an_animated_dent(scene):
    obj, region = dented_sphere()
    dented = np.array([v.co for v in obj.data.vertices])
    round_ = dented / np.linalg.norm(dented, axis=1)[:, None]
    obj.shape_key_add(name="Basis", from_mix=False)
    filled = obj.shape_key_add(name="filled", from_mix=False)
    for v, p in zip(filled.data, round_, strict=True):
        v.co = p  # the dent is full on frame 1, half on frame 2, gone on frame 3
    for frame, value in ((1, 0.0), (3, 1.0)):
        filled.value = value
        filled.keyframe_insert("value", frame=frame)
    activate(obj)
    bpy.ops.palooza.dent_pull(vertex_group="dent", frame_start=1, frame_end=3)
    for frame in (1, 2, 3):
        scene.frame_set(frame)
        keys = obj.data.shape_keys.key_blocks
        assert keys[f"palooza_dent_{frame}"].value == 1.0
        assert all(keys[f"palooza_dent_{f}"].value == 0.0 for f in (1, 2, 3) if f != frame)
        V = dented + filled.value * (round_ - dented)
        shown = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
        shown = np.array([v.co for v in shown.vertices])
        if frame == 1:  # the frame the pull is set up on
            np.testing.assert_allclose(shown, pull(V, faces(obj), region), atol=1e-5)
        # the region is filled from its surroundings, which do not move: on every frame
        # the result is round to a quarter of the full dent's depth
        assert radial_error(shown, region) < 0.25 * radial_error(dented, region)


# Delta Mush, a smoothing baseline, removes most of the dent; the default all but all.
@pytest.mark.parametrize("method, left", [("deltamush", 0.5), ("fair", 0.25)])
def test_dent_from_a_shape_key_is_pulled_toward_the_basis_rest_pose(scene, method, left):
    obj, region = dented_sphere()
    dented = np.array([v.co for v in obj.data.vertices])
    rest = dented / np.linalg.norm(dented, axis=1)[:, None]
    for v, p in zip(obj.data.vertices, rest, strict=True):
        v.co = p  # the Basis key is the round rest pose; a shape key presses the dent in
    obj.shape_key_add(name="Basis", from_mix=False)
    dent = obj.shape_key_add(name="dent", from_mix=False)
    for v, p in zip(dent.data, dented, strict=True):
        v.co = p
    dent.value = 1.0
    activate(obj)
    bpy.ops.palooza.dent_pull(vertex_group="dent", method=method, use_rest=True)
    key = obj.data.shape_keys.key_blocks["palooza_dent"]
    # the key holds Basis + (pulled - shown): what it adds to the dented mix
    pulled = dented + np.array([p.co for p in key.data]) - rest
    np.testing.assert_allclose(pulled, pull(dented, faces(obj), region, method=method,
                                            rest=rest), atol=1e-5)
    assert radial_error(pulled, region) < left * radial_error(dented, region)


def test_a_rest_pose_method_on_a_mesh_without_shape_keys_is_refused(scene):
    obj, _ = dented_sphere()
    activate(obj)
    with pytest.raises(RuntimeError, match="no shape keys"):
        bpy.ops.palooza.dent_pull(vertex_group="dent", method="deltamush")
    assert obj.data.shape_keys is None
