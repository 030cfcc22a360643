"""Render the Blender test scene headless, with Workbench and with Cycles on the CPU,
into docs/images/ (``make blender-picture``).

The scene is built from the tests' own pieces: a ball rolled live over a subdivided
bumpy ground and snapped to its limit surface, a character that follows and aims, two
hand guides on the inner shell, and the ground coloured by its float report.
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
# isort: off
import conftest  # noqa: E402  (points Blender at a temporary user folder first)
import bpy  # noqa: E402
# isort: on
import numpy as np  # noqa: E402
from scenes import activate, bumpy_ground, key_locations  # noqa: E402

OUT = conftest.ROOT / "docs" / "images"
FRAME = 40


def striped(obj, colours):
    """A colour attribute in longitude stripes, so the ball's rolling shows."""
    attribute = obj.data.color_attributes.new("stripes", 'FLOAT_COLOR', 'POINT')
    V = np.array([v.co for v in obj.data.vertices])
    band = ((np.arctan2(V[:, 1], V[:, 0]) + np.pi) / (2 * np.pi) * 12).astype(int) % 2
    attribute.data.foreach_set("color", np.array(colours)[band].ravel())
    return attribute


def material(obj, attribute, alpha=1.0):
    """A material showing the colour attribute; ``alpha`` below 1 lets the ball's
    inside (the character and its guides) show through."""
    mat = bpy.data.materials.new(obj.name)
    mat.use_nodes = True
    nodes = mat.node_tree.nodes
    bsdf = nodes["Principled BSDF"]
    colour = nodes.new("ShaderNodeVertexColor")
    colour.layer_name = attribute
    mat.node_tree.links.new(colour.outputs["Color"], bsdf.inputs["Base Color"])
    bsdf.inputs["Roughness"].default_value = 0.5
    bsdf.inputs["Alpha"].default_value = alpha
    mat.diffuse_color[3] = alpha
    obj.data.materials.append(mat)
    obj.show_transparent = alpha < 1.0


def build():
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 60
    ground = bumpy_ground()
    ground.modifiers["Subdivision"].levels = 3
    activate(ground)
    bpy.ops.palooza.float_report()
    material(ground, "palooza_float")
    bpy.ops.mesh.primitive_uv_sphere_add(radius=0.5, segments=48, ring_count=24)
    ball = bpy.context.active_object
    ball.name = "Ball"
    bpy.ops.object.shade_smooth()
    material(ball, striped(ball, [(0.9, 0.35, 0.1, 1), (0.95, 0.95, 0.9, 1)]).name, 0.45)
    frames = np.arange(1, 61, 10)
    key_locations(ball, frames, [(-2.4 + 0.08 * f, 0.6 * np.sin(f / 15.0), 2.0) for f in frames])
    scene.frame_set(1)
    activate(ball)
    bpy.ops.palooza.roll_setup(radius=0.5, ground="Ground")
    bpy.ops.palooza.snap_to_ground()
    bpy.ops.mesh.primitive_cone_add(radius1=0.18, depth=0.35, location=(0, 0, 0))
    rhino = bpy.context.active_object
    rhino.name = "Rhino"
    rhino.rotation_mode = 'QUATERNION'
    guides = []
    for side in (-1, 1):
        bpy.ops.object.empty_add(location=(0.25 * side, -0.3, 0.75))
        guides.append(bpy.context.active_object)
        bpy.ops.mesh.primitive_uv_sphere_add(radius=0.05, location=(0.25 * side, -0.3, 0.75))
        bpy.context.active_object.parent = guides[-1]
        bpy.context.active_object.matrix_parent_inverse = guides[-1].matrix_world.inverted()
    scene.frame_set(1)
    rhino.location = np.array(ball.location) + (0, 0, -0.2)
    activate(rhino, ball, *guides)
    bpy.ops.palooza.rig_setup()
    bpy.ops.palooza.aim_setup()
    scene.frame_set(FRAME)
    bpy.ops.object.camera_add(location=(3.2, -4.2, 2.8))
    camera = bpy.context.active_object
    direction = np.array(ball.location) - np.array(camera.location)
    camera.rotation_mode = 'QUATERNION'
    from mathutils import Vector

    camera.rotation_quaternion = Vector(direction).to_track_quat('-Z', 'Y')
    scene.camera = camera
    bpy.ops.object.light_add(type='SUN', rotation=(0.7, 0.2, 0.6))
    bpy.context.active_object.data.energy = 3.0
    world = bpy.data.worlds.new("World")
    world.color = (0.05, 0.06, 0.08)
    scene.world = world
    scene.render.resolution_x, scene.render.resolution_y = 640, 360
    return scene


def render(scene, engine, path):
    scene.render.engine = engine
    if engine == 'CYCLES':
        scene.cycles.device = 'CPU'
        scene.cycles.samples = 48
        scene.cycles.use_denoising = False
    else:
        shading = scene.display.shading
        shading.light, shading.color_type = 'STUDIO', 'VERTEX'
        shading.show_xray, shading.xray_alpha = False, 1.0
    scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True)


if __name__ == "__main__":
    conftest.install()
    OUT.mkdir(parents=True, exist_ok=True)
    scene = build()
    render(scene, 'BLENDER_WORKBENCH', OUT / "blender-workbench.png")
    render(scene, 'CYCLES', OUT / "blender-cycles.png")
