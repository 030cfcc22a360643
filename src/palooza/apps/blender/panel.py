"""The palooza tab of the 3D view's sidebar: the active object's role and the tools."""

import bpy


class PALOOZA_PT_tools(bpy.types.Panel):
    bl_label = "palooza"
    bl_idname = "PALOOZA_PT_tools"
    bl_space_type = 'VIEW_3D'
    bl_region_type = 'UI'
    bl_category = "palooza"

    def draw(self, context):
        layout = self.layout
        obj = context.active_object
        scene = context.scene.palooza
        box = layout.box()
        box.label(text="Rolling ball")
        if obj is not None and obj.palooza.role == 'BALL':
            box.prop(obj.palooza, "radius")
            box.prop(obj.palooza, "ground")
            box.prop(obj, "palooza_roll_enabled")
            row = box.row()
            row.operator("palooza.roll_bake")
            row.operator("palooza.roll_clear")
        else:
            box.operator("palooza.roll_setup")
        box = layout.box()
        box.label(text="Rig and path")
        box.operator("palooza.rig_setup")
        if obj is not None and obj.palooza.role == 'GUIDE':
            box.prop(obj, "palooza_guide_rolls")
        box.operator("palooza.aim_setup")
        box.prop(scene, "walk_action")
        box.prop(scene, "stride")
        box.prop(scene, "cycle_length")
        op = box.operator("palooza.cycle_link")
        op.stride, op.action = scene.stride, scene.walk_action.name if scene.walk_action else ""
        op = box.operator("palooza.retime")
        op.stride, op.cycle_length = scene.stride, scene.cycle_length
        box = layout.box()
        box.label(text="Ground contact")
        box.operator("palooza.snap_to_ground")
        box.operator("palooza.float_report")
        if scene.float_ground:
            box.label(text=f"{scene.float_ground}: float {scene.float_max:.4g}, "
                           f"sink {scene.float_min:.4g}")
            box.label(text="at ({:.3g}, {:.3g}, {:.3g})".format(*scene.float_where))
        box = layout.box()
        box.label(text="Dent pulling")
        box.prop(scene, "dent_group")
        box.prop(scene, "dent_method")
        op = box.operator("palooza.dent_pull")
        op.vertex_group, op.method = scene.dent_group, scene.dent_method


CLASSES = (PALOOZA_PT_tools,)
