# SPDX-License-Identifier: GPL-3.0-or-later
"""Compare's panel (a sub-panel of SkinKit's) and operators."""

import bpy

from ... import compat
from ...subpanel import SkinKitSubPanel
from . import compare

class SKINKIT_OT_compare_select(bpy.types.Operator):
    """Select the vertices where the two compared methods differ most (see them in Edit Mode)"""
    bl_idname = "skinkit.compare_select"
    bl_label = "Select Most Affected"
    bl_options = {'REGISTER', 'UNDO'}

    fraction: bpy.props.FloatProperty(
        name="Fraction", default=0.5, min=0.0, max=1.0, subtype='FACTOR',
        description="Select vertices whose difference is at least this fraction of the largest")

    @classmethod
    def poll(cls, context):
        obj = context.object
        return obj is not None and obj.type == 'MESH' and obj.skinkit.bound and obj.skinkit.compare

    def execute(self, context):
        obj = context.object
        if obj.mode == 'EDIT':
            self.report({'ERROR'}, "Leave Edit Mode first: the comparison is paused there")
            return {'CANCELLED'}
        count = compare.select_most_affected(obj, self.fraction)
        if count is None:
            self.report({'ERROR'}, "No compared frame yet: change frame or pose once")
            return {'CANCELLED'}
        self.report({'INFO'}, "Selected %d vertices of '%s' (Tab to see them in Edit Mode)"
                    % (count, obj.name))
        return {'FINISHED'}


class SKINKIT_OT_compare_show_heat(bpy.types.Operator):
    """Show the heat map: Solid mode with Attribute colour in this window's 3D views"""
    bl_idname = "skinkit.compare_show_heat"
    bl_label = "Show Heat in Viewport"
    bl_options = {'REGISTER'}

    @classmethod
    def poll(cls, context):
        obj = context.object
        return (obj is not None and obj.type == 'MESH' and obj.skinkit.compare
                and getattr(context, "screen", None) is not None)

    def execute(self, context):
        mesh = context.object.data
        attr = mesh.color_attributes.get(compare.HEAT_ATTRIBUTE)
        if attr is not None:
            compat.set_active_color(mesh, attr)
        if not compat.show_attribute_colors(context.screen):
            self.report({'ERROR'}, "No 3D viewport in this window")
            return {'CANCELLED'}
        return {'FINISHED'}


class SKINKIT_PT_compare(SkinKitSubPanel, bpy.types.Panel):
    bl_label = "Compare"
    bl_idname = "SKINKIT_PT_compare"

    def draw_header(self, context):
        self.layout.prop(context.object.skinkit, "compare", text="")

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        obj = context.object
        s = obj.skinkit
        layout.active = s.compare
        col = layout.column()
        col.prop(s, "compare_method")
        col.prop(s, "compare_style")
        if s.compare_style != 'NONE' or s.compare_side_by_side:
            col.prop(s, "compare_color")
        col.prop(s, "compare_side_by_side")
        if s.compare_side_by_side:
            col.prop(s, "compare_offset")
        col = layout.column()
        col.prop(s, "compare_heat")
        if s.compare_heat != 'NONE':
            col.prop(s, "compare_auto_range")
            sub = col.column()
            sub.active = not s.compare_auto_range
            sub.prop(s, "compare_range")
        fig = compare.figures.get(obj.name)
        if s.compare and fig is not None:
            col = layout.column(align=True)
            for line in figure_lines(s, fig):
                col.label(text=line)
        col = layout.column(align=True)
        col.operator("skinkit.compare_show_heat", icon='SHADING_SOLID')
        col.operator("skinkit.compare_select", icon='RESTRICT_SELECT_OFF')


def figure_lines(s, fig):
    """The live figures, one short line each."""
    lines = []
    if fig.heat_mode == 'DIFFERENCE':
        lines.append("Heat: blue 0, red %.4g" % fig.heat_scale)
    elif fig.heat_mode == 'STRESS':
        lines.append("Heat: blue -%.1f%%, red +%.1f%% area"
                     % (100 * fig.heat_scale, 100 * fig.heat_scale))
    for method in (s.method, s.compare_method):
        v = fig.volume.get(method)
        lines.append("Volume, %s: %s" % (_METHOD_NAMES.get(method, method),
                                         "open mesh" if v is None else "%+.2f%%" % v))
    lines.append("Distance, largest: %.4g (%.2f%% of size)"
                 % (fig.max_distance, 100 * fig.max_distance / max(fig.diagonal, 1e-12)))
    lines.append("Distance, mean: %.4g" % fig.mean_distance)
    return lines


_METHOD_NAMES = {'LBS': "Linear Blend", 'DQS': "Dual Quaternion", 'BLEND': "Blend",
                 'COR': "Center of Rot."}


CLASSES = (SKINKIT_OT_compare_select, SKINKIT_OT_compare_show_heat, SKINKIT_PT_compare)

register, unregister = bpy.utils.register_classes_factory(CLASSES)
