# SPDX-License-Identifier: GPL-3.0-or-later
"""The SkinKit panel in the Properties editor's Modifier tab."""

import bpy

from . import binding, ik, runtime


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
        message = runtime.status(obj)
        mod = binding.bound_armature_modifier(obj)
        if not message and mod is not None and (mod.show_viewport or mod.show_render):
            message = ("Armature modifier '%s' is on again: the mesh is deformed twice. Turn it "
                       "off, or Unbind." % mod.name)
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
        from . import compare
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


class SKINKIT_UL_correctives(bpy.types.UIList):
    def draw_item(self, context, layout, data, item, icon, active_data, active_propname):
        row = layout.row(align=True)
        row.prop(item, "name", text="", emboss=False)
        row.prop(item, "mute", text="", icon='HIDE_ON' if item.mute else 'HIDE_OFF', emboss=False)


class SKINKIT_PT_correctives(bpy.types.Panel):
    bl_label = "Correctives"
    bl_idname = "SKINKIT_PT_correctives"
    bl_space_type = 'PROPERTIES'
    bl_region_type = 'WINDOW'
    bl_context = "modifier"
    bl_parent_id = "SKINKIT_PT_skinning"
    bl_options = {'DEFAULT_CLOSED'}

    @classmethod
    def poll(cls, context):
        obj = context.object
        return obj is not None and obj.type == 'MESH' and obj.skinkit.bound

    def draw(self, context):
        layout = self.layout
        obj = context.object
        s = obj.skinkit
        row = layout.row()
        row.template_list("SKINKIT_UL_correctives", "", s, "correctives", s, "corrective_active",
                          rows=3)
        col = row.column(align=True)
        col.operator("skinkit.corrective_remove", icon='REMOVE', text="")
        col.operator("skinkit.corrective_mirror", icon='MOD_MIRROR', text="")
        row = layout.row(align=True)
        if s.corrective_sculpt is None:
            row.operator("skinkit.corrective_sculpt", icon='SCULPTMODE_HLT', text="Sculpt for Pose")
            row.operator("skinkit.corrective_edit", icon='GREASEPENCIL', text="Edit")
        else:
            row.operator("skinkit.corrective_apply", icon='CHECKMARK')
        if 0 <= s.corrective_active < len(s.correctives):
            c = s.correctives[s.corrective_active]
            col = layout.column()
            col.prop(c, "kernel")
            col.prop(c, "radius")
            col.prop(c, "reader")
            col.label(text="Drivers: " + ", ".join(d.name for d in c.drivers))


class SKINKIT_UL_ik_chains(bpy.types.UIList):
    def draw_item(self, context, layout, data, item, icon, active_data, active_propname):
        row = layout.row(align=True)
        row.prop(item, "enabled", text="")
        row.prop(item, "name", text="", emboss=False)
        message = ik.status.get((data.id_data.name, item.name))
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
        chain = ik.active_chain(arm)
        if chain is None:
            return
        col = layout.column()
        col.prop_search(chain, "upper", arm.pose, "bones")
        col.prop_search(chain, "lower", arm.pose, "bones")
        col.prop_search(chain, "end", arm.pose, "bones")
        col.prop(chain, "target")
        if chain.target is not None and chain.target.type == 'ARMATURE':
            col.prop_search(chain, "target_bone", chain.target.pose, "bones")
        col.prop(chain, "pole")
        if chain.pole is not None and chain.pole.type == 'ARMATURE':
            col.prop_search(chain, "pole_bone", chain.pole.pose, "bones")
        col.prop(chain, "pole_angle")
        col.prop(chain, "soften")
        col.prop(chain, "max_stretch")
        col.prop(chain, "weight")
        message = ik.status.get((arm.name, chain.name))
        if message:
            layout.label(text=message, icon='ERROR' if "out of reach" not in message else 'INFO')
        layout.operator("skinkit.bake_ik", icon='KEY_HLT')


_METHOD_NAMES = {'LBS': "Linear", 'DQS': "Dual Quat", 'BLEND': "Blend", 'COR': "CoR"}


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


CLASSES = (SKINKIT_PT_skinning, SKINKIT_PT_compare, SKINKIT_UL_correctives, SKINKIT_PT_correctives,
           SKINKIT_UL_ik_chains, SKINKIT_PT_ik)


register, unregister = bpy.utils.register_classes_factory(CLASSES)
