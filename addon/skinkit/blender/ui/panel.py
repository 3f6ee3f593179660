# SPDX-License-Identifier: GPL-3.0-or-later
"""The SkinKit panel in the Properties editor's Modifier tab (the features
add their sub-panels to it).

Laid out as Blender's modifier panels are (property split: names on the
left, values on the right), short enough for the factory-default
Properties width; sentences (the deformer's messages, the binding's notes)
are wrapped to the panel's width as the text measures in the UI font.
Blender draws add-on panels above the modifier stack, so the panel stays
short: one closed line on a mesh with no armature, the settings of the
binding, then closed sub-panels."""

import bpy

from .. import compat
from ..data import stack
from ..deformer import binding, live
from ..features.correctives import ui as correctives_ui


def _has_armature(obj):
    """Whether obj has something to bind to or weight for: an Armature
    modifier with an armature, or an armature parent."""
    if any(m.type == 'ARMATURE' and m.object is not None for m in obj.modifiers):
        return True
    return obj.parent is not None and obj.parent.type == 'ARMATURE'


def _is_mesh(context):
    obj = context.object
    return obj is not None and obj.type == 'MESH'


class SKINKIT_PT_skinning(bpy.types.Panel):
    """SkinKit on a mesh with an armature: Bind, then the method and the binding"""
    bl_label = "SkinKit"
    bl_idname = "SKINKIT_PT_skinning"
    bl_space_type = 'PROPERTIES'
    bl_region_type = 'WINDOW'
    bl_context = "modifier"

    @classmethod
    def poll(cls, context):
        if not _is_mesh(context):
            return False
        obj = context.object
        return (obj.skinkit.bound or _has_armature(obj)) and \
            correctives_ui.sculpt_source(context, obj) is None

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        obj = context.object
        s = obj.skinkit
        if not s.bound:
            col = layout.column()
            col.prop(s, "max_influences")
            if s.max_influences == 0:
                col.label(text="0: every influence is kept")
            sub = col.column()
            sub.active = s.max_influences > 0
            sub.prop(s, "smooth_pruning")
            col = layout.column(align=True)
            col.operator("skinkit.bind", icon='ARMATURE_DATA')
            col.operator("skinkit.auto_weights", icon='MOD_VERTEX_WEIGHT')
            return
        layout.prop(s, "method")
        if s.method == 'BLEND':
            layout.prop_search(s, "blend_group", obj, "vertex_groups")
            if not s.blend_group:
                compat.note(layout, context, "No group: half Linear Blend, half Dual "
                            "Quaternion", 'INFO')
        if s.method in {'DQS', 'BLEND'}:
            layout.prop(s, "dqs_scale")
        if s.method == 'COR':
            compat.note(layout, context, "Centers cached (%d vertices as Linear Blend)"
                        % s.cor_fallbacks if s.cor_key else "Centers are computed on first use",
                        'INFO')
        compat.note(layout, context, "%s: %d bones, %d vertices" % (
            s.armature.name if s.armature else "Armature missing", len(s.bones),
            s.vertex_count), 'ARMATURE_DATA', box=False)
        message = live.status(obj)
        mod = stack.bound_armature_modifier(obj)
        if not message and mod is not None and (mod.use_vertex_groups or mod.use_bone_envelopes):
            message = ("Armature modifier '%s' deforms again: SkinKit's result replaces it, but "
                       "Blender computes both. Turn its Vertex Groups off, or Unbind." % mod.name)
        if message:
            compat.note(layout, context, message, 'ERROR')
        for text in binding.limitations(obj):
            compat.note(layout, context, text[0].upper() + text[1:] + ".", 'INFO')
        correctives_ui.draw_pending(layout, context, obj)
        row = layout.row(align=True)
        row.operator("skinkit.rebind", icon='FILE_REFRESH')
        row.operator("skinkit.unbind", icon='X')
        layout.operator("skinkit.auto_weights", icon='MOD_VERTEX_WEIGHT')


class SKINKIT_PT_skinning_none(bpy.types.Panel):
    """SkinKit on a mesh with no armature: one closed line, and what to do"""
    bl_label = "SkinKit"
    bl_idname = "SKINKIT_PT_skinning_none"
    bl_space_type = 'PROPERTIES'
    bl_region_type = 'WINDOW'
    bl_context = "modifier"
    bl_options = {'DEFAULT_CLOSED'}

    @classmethod
    def poll(cls, context):
        if not _is_mesh(context):
            return False
        obj = context.object
        return not obj.skinkit.bound and not _has_armature(obj) and \
            correctives_ui.sculpt_source(context, obj) is None

    def draw(self, context):
        layout = self.layout
        compat.note(layout, context, "No armature: add an Armature modifier (or parent the "
                    "mesh to an armature), then Bind.", 'INFO', box=False)
        layout.operator("skinkit.auto_weights", icon='MOD_VERTEX_WEIGHT')


CLASSES = (SKINKIT_PT_skinning, SKINKIT_PT_skinning_none)

register, unregister = bpy.utils.register_classes_factory(CLASSES)
