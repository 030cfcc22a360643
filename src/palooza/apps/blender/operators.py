"""palooza's operators: each turns the selection into arrays, calls the numeric core
and writes the result back (keys, properties, shape keys). Bad input is reported with
``self.report({'ERROR'}, ...)`` before anything changes.
"""

import bpy
import numpy as np
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, StringProperty

from palooza.errors import PaloozaError
from palooza.geometry import quaternion as quat

from . import handlers, live, properties
from . import scene as bscene
from .ground import GroundSurface, stand_in_heights


def _object(name, what):
    obj = bpy.data.objects.get(name)
    if obj is None:
        raise PaloozaError(f"no {what} object named '{name}'")
    return obj


def _active(context, what):
    obj = context.active_object
    if obj is None:
        raise PaloozaError(f"no {what}: make the {what} the active object")
    return obj


def _ball(context, name=""):
    obj = _object(name, "ball") if name else _active(context, "ball")
    if obj.palooza.role != 'BALL':
        raise PaloozaError(f"'{obj.name}' is not a palooza ball (run Roll Setup on it first)")
    return obj


def _ground(name, fallback=None):
    obj = _object(name, "ground") if name else fallback
    if obj is None:
        raise PaloozaError("no ground: name a mesh object as the ground")
    GroundSurface(obj, bpy.context.evaluated_depsgraph_get())  # validates it
    return obj


def continuous(q):
    """Quaternions with signs chosen so each is in the hemisphere of the one before:
    Blender interpolates keyed quaternion components linearly."""
    q = np.array(q, dtype=float)
    flips = np.cumsum(np.einsum("ij,ij->i", q[1:], q[:-1]) < 0.0) % 2
    q[1:][flips == 1] *= -1.0
    return q


class PaloozaOperator(bpy.types.Operator):
    """Shared execute: run ``act`` and turn a PaloozaError into an error report."""

    bl_options = {'REGISTER', 'UNDO'}

    def execute(self, context):
        try:
            message = self.act(context)
        except PaloozaError as error:
            self.report({'ERROR'}, str(error))
            return {'CANCELLED'}
        if message:
            self.report({'INFO'}, message)
        handlers.apply(context.scene, context.evaluated_depsgraph_get())
        return {'FINISHED'}


class PALOOZA_OT_roll_setup(PaloozaOperator):
    """Make the active object a live rolling ball"""

    bl_idname = "palooza.roll_setup"
    bl_label = "Roll Setup"

    ground: StringProperty(name="Ground", description="Mesh object to roll on (optional)")
    radius: FloatProperty(name="Radius", min=0.0, default=0.0,
                          description="Ball radius (0: half the object's largest dimension)")

    def act(self, context):
        obj = _active(context, "ball")
        ground = _ground(self.ground) if self.ground else None
        radius = self.radius or 0.5 * max(obj.dimensions)
        if radius <= 0.0:
            raise PaloozaError(f"'{obj.name}' has no size: give the ball a radius")
        settings = obj.palooza
        settings.role, settings.baked = 'BALL', False
        settings.radius, settings.ground = radius, ground
        obj.rotation_mode = 'QUATERNION'
        live.forget(obj.name)
        return f"'{obj.name}' rolls (radius {radius:g})"


class PALOOZA_OT_roll_bake(PaloozaOperator):
    """Bake the live roll to rotation keys on every frame and switch the live solve off"""

    bl_idname = "palooza.roll_bake"
    bl_label = "Bake Roll"

    def act(self, context):
        obj = _ball(context)
        solve = live.ball_solve(obj, context.scene, context.evaluated_depsgraph_get())
        bscene.key_per_frame(obj, "rotation_quaternion", solve.frames,
                             continuous(solve.orientations()))
        obj.palooza.baked = True
        return f"baked {len(solve.frames)} frames"


class PALOOZA_OT_roll_clear(PaloozaOperator):
    """Remove the baked rotation keys and make the roll live again"""

    bl_idname = "palooza.roll_clear"
    bl_label = "Clear Bake"

    def act(self, context):
        obj = _ball(context)
        bscene.remove_fcurves(obj, "rotation_quaternion")
        obj.palooza.baked = False
        live.forget(obj.name)


class PALOOZA_OT_rig_setup(PaloozaOperator):
    """The active object follows the ball without rolling; selected empties become
    hand/foot guides on the ball's inner shell"""

    bl_idname = "palooza.rig_setup"
    bl_label = "Rig Setup"

    ball: StringProperty(name="Ball", description="The ball (default: the selected ball)")
    thickness: FloatProperty(name="Shell thickness", min=0.0, default=0.02, unit='LENGTH')

    def act(self, context):
        character = _active(context, "character")
        if self.ball:
            ball = _ball(context, self.ball)
        else:
            ball = next((o for o in context.selected_objects if o.palooza.role == 'BALL'), None)
            if ball is None:
                raise PaloozaError("no ball: select a palooza ball or name it")
        if character == ball:
            raise PaloozaError("the character must not be the ball")
        guides = [o for o in context.selected_objects if o.type == 'EMPTY' and o != character]
        solve = live.ball_solve(ball, context.scene, context.evaluated_depsgraph_get())
        frame = context.scene.frame_current
        centre = solve.positions[solve.index(frame)]
        seen = {}
        for guide in guides:
            offset = bscene.location(guide) - centre
            if not np.linalg.norm(offset) > 0.0:
                raise PaloozaError(f"guide '{guide.name}' sits at the ball's centre")
            seen[guide.name] = offset / np.linalg.norm(offset)
        ball.palooza.thickness = self.thickness
        character.palooza.role, character.palooza.ball = 'CHARACTER', ball
        character.palooza.offset = bscene.location(character) - centre
        # A guide keeps where it points in ball space; the rig takes that direction on
        # the first frame.
        back = quat.multiply(solve.orientation(solve.start),
                             quat.conjugate(solve.orientation(frame)))
        for guide in guides:
            guide.palooza.role, guide.palooza.ball = 'GUIDE', ball
            guide.palooza.direction = quat.rotate(back, seen[guide.name])
        live.touch(character.name)
        return f"'{character.name}' follows '{ball.name}' with {len(guides)} guide(s)"


class PALOOZA_OT_aim_setup(PaloozaOperator):
    """Aim the active object along its motion, up from the ground normal (live, or baked
    to keys)"""

    bl_idname = "palooza.aim_setup"
    bl_label = "Aim Setup"

    forward: EnumProperty(name="Forward", items=[(k, k, "") for k in ("X", "-X", "Y", "-Y")],
                          default='-Y')
    bake: BoolProperty(name="Bake", description="Key the rotation on every frame")

    def act(self, context):
        obj = _active(context, "character")
        if obj.palooza.role in ('BALL', 'GUIDE'):
            raise PaloozaError(f"'{obj.name}' is a palooza {obj.palooza.role.lower()}, "
                               "not a character")
        obj.palooza.forward = self.forward
        obj.rotation_mode = 'QUATERNION'
        live.touch(obj.name)
        depsgraph = context.evaluated_depsgraph_get()
        q = live.aim_orientations(obj, context.scene, depsgraph)
        if self.bake:
            bscene.key_per_frame(obj, "rotation_quaternion", bscene.frame_range(context.scene),
                                 continuous(q))
            obj.palooza.aim = False
            return f"aim baked on {len(q)} frames"
        obj.palooza.aim = True
        return None


TRACK = "palooza walk"


class PALOOZA_OT_cycle_link(PaloozaOperator):
    """Play a walk action as an NLA strip whose time follows the distance travelled"""

    bl_idname = "palooza.cycle_link"
    bl_label = "Link Walk Cycle"

    action: StringProperty(name="Walk action", description="The cycle (its frame range is "
                                                            "one full cycle: two steps)")
    stride: FloatProperty(name="Stride", min=1e-6, default=1.0, unit='LENGTH',
                          description="Distance travelled in one full cycle")
    target: StringProperty(name="Target", description="Object that plays the cycle (default: "
                                                      "the active object)")

    def act(self, context):
        obj = _active(context, "character")
        action = bpy.data.actions.get(self.action)
        if action is None:
            raise PaloozaError(f"no action named '{self.action}'")
        target = _object(self.target, "target") if self.target else obj
        start, end = action.frame_range
        length = end - start
        if not length > 0:
            raise PaloozaError(f"action '{action.name}' spans no frames")
        scene = context.scene
        frames = bscene.frame_range(scene)
        positions = live.follower_positions(obj, scene, context.evaluated_depsgraph_get())
        from palooza.cycle import cycle_frames  # scipy loads on first use

        phase = cycle_frames(positions, self.stride, length, normals=bscene.UP, wrap=False)
        anim = target.animation_data_create()
        if (old := anim.nla_tracks.get(TRACK)) is not None:
            anim.nla_tracks.remove(old)
        track = anim.nla_tracks.new()
        track.name = TRACK
        strip = track.strips.new(action.name, int(frames[0]), action)
        strip.frame_end = float(frames[-1])
        strip.use_animated_time = True
        strip.use_animated_time_cyclic = True
        fc = strip.fcurves.find("strip_time")
        while len(fc.keyframe_points):
            fc.keyframe_points.remove(fc.keyframe_points[0])
        fc.keyframe_points.add(len(frames))
        fc.keyframe_points.foreach_set(
            "co", np.column_stack((frames, start + phase)).astype(np.float32).ravel())
        fc.keyframe_points.foreach_set("interpolation", [1] * len(frames))
        fc.update()
        return f"'{action.name}' linked on '{target.name}' ({phase[-1] / length:.2f} cycles)"


class PALOOZA_OT_retime(PaloozaOperator):
    """Retime the active object's keyed (blocking) path to the walk cycle's speed"""

    bl_idname = "palooza.retime"
    bl_label = "Retime to Cycle"

    stride: FloatProperty(name="Stride", min=1e-6, default=1.0, unit='LENGTH')
    cycle_length: FloatProperty(name="Cycle length", min=1e-6, default=24.0,
                                description="Frames in one full cycle")
    ease: FloatProperty(name="Ease", min=0.0, default=0.0,
                        description="Frames to speed up from and slow down to each hold")

    def act(self, context):
        obj = _active(context, "character")
        keys = sorted({k.co.x for fc in bscene.fcurves(obj) if fc.data_path == "location"
                       for k in fc.keyframe_points})
        if len(keys) < 2:
            raise PaloozaError(f"'{obj.name}' has fewer than two location keys to retime")
        source = np.arange(int(round(keys[0])), int(round(keys[-1])) + 1)
        from palooza.cycle import retime  # scipy loads on first use

        times = retime(bscene.sample(obj, "location", source), self.stride,
                       self.cycle_length, ease=self.ease)
        positions = bscene.sample(obj, "location", source[0] + times)
        frames = source[0] + np.arange(len(times))
        bscene.key_per_frame(obj, "location", frames, positions)
        return f"retimed {len(source)} blocking frames to {len(frames)}"


class PALOOZA_OT_snap_to_ground(PaloozaOperator):
    """Put the active ball one radius from the ground's limit surface and the other
    selected objects (feet) on it, on every frame they are animated"""

    bl_idname = "palooza.snap_to_ground"
    bl_label = "Snap to Ground"

    ground: StringProperty(name="Ground", description="Default: the ball's ground")

    def act(self, context):
        ball = _ball(context)
        ground = _ground(self.ground, ball.palooza.ground)
        surface = GroundSurface(ground, context.evaluated_depsgraph_get())
        worst = []
        for obj in [ball] + [o for o in context.selected_objects if o not in (ball, ground)]:
            animated = bscene.fcurve(obj, "location") is not None
            frames = (bscene.frame_range(context.scene) if animated
                      else np.array([context.scene.frame_current]))
            positions = bscene.sample(obj, "location", frames)
            if obj == ball:
                placed, gap = surface.rest(positions, ball.palooza.radius)
            else:
                placed, _, gap = surface.closest(positions)
            worst.append(float(np.abs(gap).max()))
            if animated:
                bscene.key_per_frame(obj, "location", frames, placed)
            else:
                obj.location = placed[0]
        live.forget(ball.name)
        return f"snapped {len(worst)} object(s); largest gap corrected {max(worst):.4g}"


class PALOOZA_OT_float_report(PaloozaOperator):
    """How far the ground's polygons float above its limit surface: numbers in the panel,
    heights as the colour attribute 'palooza_float'"""

    bl_idname = "palooza.float_report"
    bl_label = "Float Report"

    ground: StringProperty(name="Ground", description="Default: the active object")

    def act(self, context):
        ground = _ground(self.ground, context.active_object)
        surface = GroundSurface(ground, context.evaluated_depsgraph_get())
        if not surface.limit:
            raise PaloozaError(f"'{ground.name}' has no Subdivision Surface modifier: its "
                               "polygons are its surface")
        points, heights = stand_in_heights(ground, surface)
        report = context.scene.palooza
        top = int(np.argmax(heights))
        report.float_ground = ground.name
        report.float_max, report.float_min = float(heights.max()), float(heights.min())
        report.float_where = points[top]
        n = len(ground.data.vertices)
        scale = max(float(np.abs(heights).max()), 1e-12)
        h = heights[:n] / scale
        colours = np.ones((n, 4))
        colours[:, 1] = 1.0 - np.abs(h)
        colours[:, 2] = np.where(h > 0, 1.0 - h, 1.0)
        colours[:, 0] = np.where(h < 0, 1.0 + h, 1.0)
        attribute = ground.data.color_attributes.get("palooza_float") or \
            ground.data.color_attributes.new("palooza_float", 'FLOAT_COLOR', 'POINT')
        attribute.data.foreach_set("color", colours.astype(np.float32).ravel())
        ground.data.update()
        return (f"'{ground.name}' floats up to {heights.max():.4g} at "
                f"({', '.join(f'{c:.3g}' for c in points[top])}); deepest sink {heights.min():.4g}")


class PALOOZA_OT_dent_pull(PaloozaOperator):
    """Pull the dents out of a vertex group as a shape key (one per frame over a range)"""

    bl_idname = "palooza.dent_pull"
    bl_label = "Pull Dents"

    vertex_group: StringProperty(name="Vertex group", default="dent")
    method: EnumProperty(name="Method", items=properties.DENT_METHODS, default="fair")
    frame_start: IntProperty(name="Start", default=0, description="0: the current frame only")
    frame_end: IntProperty(name="End", default=0)
    use_rest: BoolProperty(name="Rest pose", default=False,
                           description="Pull toward the Basis shape key's detail (the rest "
                                       "pose the shape keys deform); deltamush always does")

    def act(self, context):
        obj = _active(context, "mesh")
        _, counts, indices = bscene.mesh_arrays(obj, world=False)
        weights = bscene.vertex_group_weights(obj, self.vertex_group)
        faces = bscene.polygons(counts, indices)
        scene = context.scene
        frames = ([scene.frame_current] if self.frame_start == 0
                  else list(range(self.frame_start, max(self.frame_end, self.frame_start) + 1)))
        shapes = []
        puller = None
        for frame in frames:
            scene.frame_set(frame)
            V = _shape(obj)
            if puller is None:
                from palooza.dent import Puller  # scipy loads on first use, not at start

                rest = _rest(obj) if self.use_rest or self.method == "deltamush" else None
                puller = Puller(V, faces, weights, method=self.method, rest=rest)
            shapes.append((frame, V, puller(V)))
        if obj.data.shape_keys is None:
            obj.shape_key_add(name="Basis", from_mix=False)
        basis = _coordinates(obj.data.shape_keys.reference_key.data)
        for frame, V, pulled in shapes:
            name = "palooza_dent" if len(frames) == 1 else f"palooza_dent_{frame}"
            key = obj.data.shape_keys.key_blocks.get(name) or obj.shape_key_add(name=name)
            key.data.foreach_set("co", (basis + pulled - V).astype(np.float32).ravel())
            key.value = 1.0
            if len(frames) > 1:
                for f, value in ((frame - 1, 0.0), (frame, 1.0), (frame + 1, 0.0)):
                    key.value = value
                    key.keyframe_insert("value", frame=f)
        scene.frame_set(frames[0])
        moved = max(float(np.abs(p - v).max()) for _, v, p in shapes)
        return f"pulled '{self.vertex_group}' on {len(frames)} frame(s); largest move {moved:.4g}"


def _coordinates(points):
    out = np.empty(len(points) * 3)
    points.foreach_get("co", out)
    return out.reshape(-1, 3)


def _rest(obj):
    """The rest pose of a mesh whose dents come from its shape keys: the Basis key."""
    if obj.data.shape_keys is None:
        raise PaloozaError(f"'{obj.name}' has no shape keys: a rest pose is its Basis key")
    return _coordinates(obj.data.shape_keys.reference_key.data)


def _shape(obj):
    """The mesh's vertex positions at this frame: its relative shape keys mixed, palooza's
    own left out (object space; shape-key vertex groups are not applied)."""
    keys = obj.data.shape_keys
    if keys is None:
        return _coordinates(obj.data.vertices)
    mix = _coordinates(keys.reference_key.data)
    for key in keys.key_blocks[1:]:
        if not key.name.startswith("palooza_dent") and not key.mute and key.value != 0.0:
            mix += key.value * (_coordinates(key.data) - _coordinates(key.relative_key.data))
    return mix


CLASSES = (
    PALOOZA_OT_roll_setup, PALOOZA_OT_roll_bake, PALOOZA_OT_roll_clear, PALOOZA_OT_rig_setup,
    PALOOZA_OT_aim_setup, PALOOZA_OT_cycle_link, PALOOZA_OT_retime, PALOOZA_OT_snap_to_ground,
    PALOOZA_OT_float_report, PALOOZA_OT_dent_pull,
)
