"""Bad input in Blender: each operator reports a clear error and changes nothing."""

import bpy
import numpy as np
import pytest

from .scenes import activate, add_ball


def state():
    """Everything the operators could change, comparable with ==."""
    objects = []
    for o in bpy.data.objects:
        keys = o.data.shape_keys if o.type == 'MESH' else None
        objects.append((o.name, o.type, tuple(o.location), o.rotation_mode,
                        tuple(o.rotation_quaternion), o.palooza.role, o.palooza.radius,
                        o.palooza.ground, o.animation_data is not None,
                        None if keys is None else tuple(k.name for k in keys.key_blocks),
                        len(o.data.vertices) if o.type == 'MESH' else 0))
    return objects, len(bpy.data.actions), len(bpy.data.shape_keys)


def mesh_object(name, vertices, faces):
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(vertices, [], faces)
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.collection.objects.link(obj)
    return obj


def no_ball():
    add_ball()
    activate(bpy.data.objects["Ball"])
    bpy.context.view_layer.objects.active = None
    return lambda: bpy.ops.palooza.roll_setup(radius=0.5)


def not_a_ball():
    activate(add_ball())
    return lambda: bpy.ops.palooza.roll_bake()


def non_mesh_ground():
    bpy.ops.object.empty_add()
    bpy.context.active_object.name = "Floor"
    activate(add_ball())
    return lambda: bpy.ops.palooza.roll_setup(radius=0.5, ground="Floor")


def empty_vertex_group():
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=2)
    obj = bpy.context.active_object
    obj.vertex_groups.new(name="dent")
    activate(obj)
    return lambda: bpy.ops.palooza.dent_pull(vertex_group="dent")


def non_manifold_mesh():
    # three triangles on one edge, and a closed tetrahedron elsewhere
    vertices = [(0, 0, 0), (1, 0, 0), (0.5, 1, 0), (0.5, -1, 0), (0.5, 0, 1)]
    obj = mesh_object("Fin", vertices, [(0, 1, 2), (1, 0, 3), (0, 1, 4)])
    obj.vertex_groups.new(name="dent").add([2, 3, 4], 1.0, 'REPLACE')
    activate(obj)
    return lambda: bpy.ops.palooza.dent_pull(vertex_group="dent")


@pytest.mark.parametrize("make, message", [
    (no_ball, "no ball"),
    (not_a_ball, "is not a palooza ball"),
    (non_mesh_ground, "'Floor' is an empty, not a mesh"),
    (empty_vertex_group, "vertex group 'dent' of 'Icosphere' is empty"),
    (non_manifold_mesh, "non-manifold mesh"),
], ids=["no ball", "not a ball", "non-mesh ground", "empty vertex group", "non-manifold mesh"])
def test_bad_input_is_reported_and_changes_nothing(scene, make, message):
    run = make()
    before = state()
    with pytest.raises(RuntimeError, match=message):
        run()
    assert state() == before
    assert np.all([o.palooza.role == 'NONE' for o in bpy.data.objects])
