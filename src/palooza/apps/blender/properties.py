"""palooza's settings on Blender objects and scenes (PropertyGroups), and the per-frame
switches animators key: ``Object.palooza_roll_enabled`` and ``Object.palooza_guide_rolls``.
"""

import bpy
from bpy.props import (
    BoolProperty,
    EnumProperty,
    FloatProperty,
    FloatVectorProperty,
    PointerProperty,
    StringProperty,
)

from . import live

# palooza.dent.METHODS, listed here so that Blender's start does not import scipy (the
# tests check that the two agree).
DENT_METHODS = [(m, m, "") for m in ("fair", "geodesic", "biharmonic", "laplacian", "taubin",
                                       "flow", "deltamush")]
_AXES = {"X": (1, 0, 0), "-X": (-1, 0, 0), "Y": (0, 1, 0), "-Y": (0, -1, 0)}


def _resolve(self, context):
    """Settings that change a ball's solve (radius, ground) drop its cache."""
    live.forget(self.id_data.name)


def _is_mesh(self, obj):
    return obj.type == 'MESH'


class PaloozaObjectSettings(bpy.types.PropertyGroup):
    role: EnumProperty(
        name="Role",
        items=[('NONE', "None", "Not driven by palooza"),
               ('BALL', "Ball", "Rolls from its motion"),
               ('CHARACTER', "Character", "Follows a ball without rolling"),
               ('GUIDE', "Guide", "A hand or foot on the ball's inner shell")],
        default='NONE')
    baked: BoolProperty(name="Baked", description="Rotation baked to keys (live solve off)")
    radius: FloatProperty(name="Radius", min=1e-6, default=1.0, unit='LENGTH', update=_resolve)
    ground: PointerProperty(name="Ground", type=bpy.types.Object, poll=_is_mesh,
                            update=_resolve,
                            description="Mesh to roll on (its limit surface with a "
                                        "Subdivision Surface modifier)")
    thickness: FloatProperty(name="Shell thickness", min=0.0, default=0.02, unit='LENGTH')
    ball: PointerProperty(name="Ball", type=bpy.types.Object,
                          description="The ball a character or guide belongs to")
    offset: FloatVectorProperty(name="Offset", size=3, unit='LENGTH',
                                description="Character position relative to the ball centre")
    direction: FloatVectorProperty(name="Direction", size=3,
                                   description="A guide's world direction from the centre on "
                                               "the first frame")
    aim: BoolProperty(name="Aim", description="Face along the motion (live)")
    forward: EnumProperty(name="Forward", items=[(k, k, f"Forward axis {k}") for k in _AXES],
                          default='-Y')

    @property
    def forward_vector(self):
        return _AXES[self.forward]


class PaloozaSceneSettings(bpy.types.PropertyGroup):
    dent_group: StringProperty(name="Vertex group", default="dent")
    dent_method: EnumProperty(name="Method", items=DENT_METHODS, default="fair")
    stride: FloatProperty(name="Stride", min=1e-6, default=1.0, unit='LENGTH',
                          description="Distance travelled in one full walk cycle")
    walk_action: PointerProperty(name="Walk cycle", type=bpy.types.Action)
    cycle_length: FloatProperty(name="Cycle length", min=1e-6, default=24.0,
                                description="Frames in one full cycle (for Retime)")
    float_ground: StringProperty(name="Float report ground")
    float_max: FloatProperty(name="Largest float", unit='LENGTH')
    float_min: FloatProperty(name="Deepest sink", unit='LENGTH')
    float_where: FloatVectorProperty(name="Where", size=3, unit='LENGTH')


CLASSES = (PaloozaObjectSettings, PaloozaSceneSettings)


def register():
    bpy.types.Object.palooza = PointerProperty(type=PaloozaObjectSettings)
    bpy.types.Scene.palooza = PointerProperty(type=PaloozaSceneSettings)
    bpy.types.Object.palooza_roll_enabled = BoolProperty(
        name="Roll", default=True,
        description="Whether the ball rolls on the step into this frame (key it)")
    bpy.types.Object.palooza_guide_rolls = BoolProperty(
        name="Rolls with ball", default=True,
        description="Whether this guide rolls with the ball (on) or slides (off) on the "
                    "step into this frame (key it)")


def unregister():
    for owner, name in ((bpy.types.Object, "palooza"), (bpy.types.Scene, "palooza"),
                        (bpy.types.Object, "palooza_roll_enabled"),
                        (bpy.types.Object, "palooza_guide_rolls")):
        delattr(owner, name)
