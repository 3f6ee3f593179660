# SPDX-License-Identifier: GPL-3.0-or-later
"""The SkinKit IK panel (Armature data tab) and its operators."""

import bpy

from ... import compat
from . import chains

def _armature(context):
    obj = context.object
    return obj if obj is not None and obj.type == 'ARMATURE' else None


class SKINKIT_OT_ik_chain_add(bpy.types.Operator):
    """Add a two-bone IK chain from the active bone (the lower bone: forearm, shin) and its parent"""
    bl_idname = "skinkit.ik_chain_add"
    bl_label = "Add IK Chain"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        return _armature(context) is not None

    def execute(self, context):
        arm = _armature(context)
        # The active bone in any mode: Pose Mode's active pose bone, else the
        # armature's active bone (what was last clicked, kept in Object Mode).
        active = getattr(context, "active_pose_bone", None)
        if active is None and arm.data.bones.active is not None:
            active = arm.pose.bones.get(arm.data.bones.active.name)
        if active is None or active.parent is None:
            self.report({'ERROR'}, "Pick the chain's lower bone (forearm, shin) in Pose Mode, "
                        "whose parent is its upper bone, then press + again"
                        if active is None else
                        "'%s' has no parent bone: pick the chain's lower bone (forearm, shin)"
                        % active.name)
            return {'CANCELLED'}
        chains = arm.skinkit.ik_chains
        names = {c.name for c in chains}
        name, i = active.name, 2
        while name in names:
            name = "%s.%03d" % (active.name, i)
            i += 1
        chain = chains.add()
        chain.name = name
        chain.upper, chain.lower = active.parent.name, active.name
        arm.skinkit.ik_active = len(chains) - 1
        self.report({'INFO'}, "IK chain '%s': '%s' and '%s'; now pick its Target"
                    % (name, active.parent.name, active.name))
        return {'FINISHED'}


class SKINKIT_OT_ik_chain_remove(bpy.types.Operator):
    """Remove the selected IK chain (the bones keep their current pose)"""
    bl_idname = "skinkit.ik_chain_remove"
    bl_label = "Remove IK Chain"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        arm = _armature(context)
        return arm is not None and chains.active_chain(arm) is not None

    def execute(self, context):
        arm = _armature(context)
        arm.skinkit.ik_chains.remove(arm.skinkit.ik_active)
        arm.skinkit.ik_active = max(0, arm.skinkit.ik_active - 1)
        return {'FINISHED'}


class SKINKIT_OT_bake_ik(bpy.types.Operator):
    """Bake the selected IK chain over a frame range to FK keys on its two bones, keep only the keys needed within the error bound, and turn the chain off"""
    bl_idname = "skinkit.bake_ik"
    bl_label = "Bake IK"
    bl_options = {'REGISTER', 'UNDO'}

    frame_start: bpy.props.IntProperty(name="Start", default=1,
                                       description="First frame to bake (without Scene Range)")
    frame_end: bpy.props.IntProperty(name="End", default=250,
                                     description="Last frame to bake (without Scene Range)")
    tolerance: bpy.props.FloatProperty(
        name="Error Bound", default=0.001, min=0.0, precision=5, unit='LENGTH',
        description="A key is dropped when interpolating its neighbours keeps every joint within "
                    "this distance (world space) of the baked pose")
    use_scene_range: bpy.props.BoolProperty(
        name="Scene Range", default=True,
        description="Bake the scene's frame range (its Start and End in the Timeline) instead "
                    "of Start and End here")

    @classmethod
    def poll(cls, context):
        arm = _armature(context)
        return arm is not None and chains.active_chain(arm) is not None

    def execute(self, context):
        arm = _armature(context)
        chain = chains.active_chain(arm)
        message = chains.chain_error(chain, arm)
        if message:
            self.report({'ERROR'}, message)
            return {'CANCELLED'}
        scene = context.scene
        start, end = ((scene.frame_start, scene.frame_end) if self.use_scene_range
                      else (self.frame_start, self.frame_end))
        if end < start:
            self.report({'ERROR'}, "The frame range is empty (%d-%d)" % (start, end))
            return {'CANCELLED'}
        wm = context.window_manager
        try:
            frames, kept = chains.bake(arm, chain, start, end, self.tolerance,
                                   progress=wm if wm and wm.windows else None)
        except ValueError as e:
            self.report({'ERROR'}, str(e))
            return {'CANCELLED'}
        self.report({'INFO'}, "Baked '%s' over frames %d-%d: kept %d of %d keys per bone"
                    % (chain.name, start, end, len(kept), len(frames)))
        return {'FINISHED'}


class SKINKIT_UL_ik_chains(bpy.types.UIList):
    def draw_item(self, context, layout, data, item, icon, active_data, active_propname):
        row = layout.row(align=True)
        row.prop(item, "enabled", text="")
        row.prop(item, "name", text="", emboss=False)
        message = chains.status.get((data.id_data.name, item.name))
        if message:
            row.label(text="", icon='ERROR')


class SKINKIT_PT_ik(bpy.types.Panel):
    bl_label = "SkinKit IK"
    bl_idname = "SKINKIT_PT_ik"
    bl_space_type = 'PROPERTIES'
    bl_region_type = 'WINDOW'
    bl_context = "data"

    @classmethod
    def poll(cls, context):
        obj = context.object
        return obj is not None and obj.type == 'ARMATURE'

    def draw(self, context):
        layout = self.layout
        arm = context.object
        s = arm.skinkit
        row = layout.row()
        row.template_list("SKINKIT_UL_ik_chains", "", s, "ik_chains", s, "ik_active", rows=3)
        col = row.column(align=True)
        col.operator("skinkit.ik_chain_add", icon='ADD', text="")
        col.operator("skinkit.ik_chain_remove", icon='REMOVE', text="")
        chain = chains.active_chain(arm)
        if chain is None:
            return
        col = layout.column()
        col.use_property_split = True
        col.use_property_decorate = False
        col.prop_search(chain, "upper", arm.pose, "bones")
        col.prop_search(chain, "lower", arm.pose, "bones")
        col.prop_search(chain, "end", arm.pose, "bones")
        col.prop(chain, "target")
        if chain.target is not None and chain.target.type == 'ARMATURE':
            col.prop_search(chain, "target_bone", chain.target.pose, "bones", text="Bone")
        col.prop(chain, "pole")
        if chain.pole is not None and chain.pole.type == 'ARMATURE':
            col.prop_search(chain, "pole_bone", chain.pole.pose, "bones", text="Bone")
        col.prop(chain, "pole_angle")
        col.prop(chain, "soften")
        col.prop(chain, "max_stretch")
        col.prop(chain, "weight")
        message = chains.status.get((arm.name, chain.name))
        if message:
            compat.note(layout, context, message[0].upper() + message[1:],
                        'ERROR' if "out of reach" not in message else 'INFO')
        layout.operator("skinkit.bake_ik", icon='KEY_HLT')


CLASSES = (SKINKIT_OT_ik_chain_add, SKINKIT_OT_ik_chain_remove, SKINKIT_OT_bake_ik,
           SKINKIT_UL_ik_chains, SKINKIT_PT_ik)

register, unregister = bpy.utils.register_classes_factory(CLASSES)
