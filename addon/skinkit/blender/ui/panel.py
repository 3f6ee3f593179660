# SPDX-License-Identifier: GPL-3.0-or-later
"""The SkinKit panel in the Properties editor's Modifier tab (the features
add their sub-panels to it)."""

import bpy

from ..data import stack
from ..deformer import binding, live


class SKINKIT_PT_skinning(bpy.types.Panel):
    bl_label = "SkinKit"
    bl_idname = "SKINKIT_PT_skinning"
    bl_space_type = 'PROPERTIES'
    bl_region_type = 'WINDOW'
    bl_context = "modifier"

    @classmethod
    def poll(cls, context):
        obj = context.object
        return obj is not None and obj.type == 'MESH'

    def draw(self, context):
        layout = self.layout
        obj = context.object
        s = obj.skinkit
        if not s.bound:
            col = layout.column(align=True)
            col.prop(s, "max_influences")
            row = col.row()
            row.active = s.max_influences > 0
            row.prop(s, "smooth_pruning")
            row = layout.row(align=True)
            row.operator("skinkit.bind", icon='ARMATURE_DATA')
            row.operator("skinkit.auto_weights", icon='MOD_VERTEX_WEIGHT')
            return
        layout.column(align=True).prop(s, "method", expand=True)
        if s.method == 'BLEND':
            layout.prop_search(s, "blend_group", obj, "vertex_groups", text="Blend Group")
            if not s.blend_group:
                layout.label(text="No group: half Linear, half Dual Quaternion", icon='INFO')
        if s.method in {'DQS', 'BLEND'}:
            layout.prop(s, "dqs_scale")
        if s.method == 'COR':
            layout.label(text="Centers cached (%d vertices as Linear Blend)" % s.cor_fallbacks
                         if s.cor_key else "Centers are computed on first use", icon='INFO')
        col = layout.column(align=True)
        col.label(text="Armature: %s" % (s.armature.name if s.armature else "(missing)"),
                  icon='ARMATURE_DATA')
        col.label(text="%d bones, %d vertices" % (len(s.bones), s.vertex_count))
        message = live.status(obj)
        mod = stack.bound_armature_modifier(obj)
        if not message and mod is not None and (mod.use_vertex_groups or mod.use_bone_envelopes):
            message = ("Armature modifier '%s' deforms again: SkinKit's result replaces it, but "
                       "Blender computes both. Turn its Vertex Groups off, or Unbind." % mod.name)
        # Characters per line that fit the panel (icon and margins aside).
        width = max(16, int(context.region.width / (7.0 * context.preferences.view.ui_scale)) - 6)
        if message:
            _note(layout, message, 'ERROR', width)
        for note in binding.limitations(obj):
            _note(layout, note[0].upper() + note[1:] + ".", 'INFO', width)
        row = layout.row(align=True)
        row.operator("skinkit.rebind", icon='FILE_REFRESH')
        row.operator("skinkit.unbind", icon='X')
        layout.operator("skinkit.auto_weights", icon='MOD_VERTEX_WEIGHT')


def _note(layout, text, icon, width):
    box = layout.box()
    col = box.column(align=True)
    col.scale_y = 0.8
    for i, line in enumerate(_wrap(text, width)):
        col.label(text=line, icon=icon if i == 0 else 'BLANK1')


def _wrap(text, width):
    words, lines, line = text.split(), [], ""
    for word in words:
        if line and len(line) + 1 + len(word) > width:
            lines.append(line)
            line = word
        else:
            line = (line + " " + word).strip()
    if line:
        lines.append(line)
    return lines


CLASSES = (SKINKIT_PT_skinning,)

register, unregister = bpy.utils.register_classes_factory(CLASSES)
