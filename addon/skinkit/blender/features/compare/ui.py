# SPDX-License-Identifier: GPL-3.0-or-later
"""Compare's panel (a sub-panel of SkinKit's) and operators."""

import bpy

from ... import compat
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


class SKINKIT_PT_compare(bpy.types.Panel):
    bl_label = "Compare"
    bl_idname = "SKINKIT_PT_compare"
    bl_space_type = 'PROPERTIES'
    bl_region_type = 'WINDOW'
    bl_context = "modifier"
    bl_parent_id = "SKINKIT_PT_skinning"

    @classmethod
    def poll(cls, context):
        obj = context.object
        return obj is not None and obj.type == 'MESH' and obj.skinkit.bound

    def draw_header(self, context):
        self.layout.prop(context.object.skinkit, "compare", text="")

    def draw(self, context):
        layout = self.layout
        obj = context.object
        s = obj.skinkit
        layout.active = s.compare
        layout.prop(s, "compare_method")
        row = layout.row(align=True)
        row.prop(s, "compare_style", text="")
        row.prop(s, "compare_color", text="")
        row = layout.row(align=True)
        row.prop(s, "compare_side_by_side")
        sub = row.row(align=True)
        sub.active = s.compare_side_by_side
        sub.prop(s, "compare_offset", text="")
        layout.prop(s, "compare_heat")
        if s.compare_heat != 'NONE':
            row = layout.row(align=True)
            row.prop(s, "compare_auto_range")
            sub = row.row(align=True)
            sub.active = not s.compare_auto_range
            sub.prop(s, "compare_range")
        fig = compare.figures.get(obj.name)
        if not s.compare or fig is None:
            return
        col = layout.column(align=True)
        if fig.heat_mode == 'DIFFERENCE':
            col.label(text="Heat: blue 0 to red %.4g (distance)" % fig.heat_scale, icon='COLOR')
        elif fig.heat_mode == 'STRESS':
            col.label(text="Heat: blue -%.1f%% .. white 0 .. red +%.1f%% (area)"
                      % (100 * fig.heat_scale, 100 * fig.heat_scale), icon='COLOR')
        for method in (s.method, s.compare_method):
            v = fig.volume.get(method)
            col.label(text="Volume %s: %s" % (_METHOD_NAMES.get(method, method),
                                             "open mesh" if v is None else "%+.2f%%" % v))
        col.label(text="Distance: max %.4g (%.2f%% of size), mean %.4g"
                  % (fig.max_distance, 100 * fig.max_distance / max(fig.diagonal, 1e-12),
                     fig.mean_distance))
        row = layout.row(align=True)
        row.operator("skinkit.compare_select", icon='RESTRICT_SELECT_OFF')
        row.operator("skinkit.compare_show_heat", icon='SHADING_SOLID')


_METHOD_NAMES = {'LBS': "Linear", 'DQS': "Dual Quat", 'BLEND': "Blend", 'COR': "CoR"}


CLASSES = (SKINKIT_OT_compare_select, SKINKIT_OT_compare_show_heat, SKINKIT_PT_compare)

register, unregister = bpy.utils.register_classes_factory(CLASSES)
