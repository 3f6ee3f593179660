# SPDX-License-Identifier: GPL-3.0-or-later
"""SkinKit's panels as an artist meets them, in the real window at the
factory layout of a 1920x1080 screen (Properties editor 333 px wide), on
the twisting forearm:

- every text SkinKit draws fits the width its layout gives it (layout_fit:
  Blender's own layout tree against the text's width in the UI font); the
  checker itself is shown to catch a too-long label, a crowded row and the
  Compare row that 3.4 cut to "Sid..." before;
- the panel is compact: one closed line on a mesh without an armature, the
  sub-panels closed by default;
- the correctives workflow leads on: the sculpt copy has its own panel with
  Apply, Cancel and Back to Rig, Apply refuses an unsculpted copy, Cancel
  and Apply select the rigged mesh again;
- IK "+" from Object Mode makes a chain from the active bone, named after it,
  or says what to pick;
- Automatic Weights on a mesh with weights asks first, with its options;
- every property and enum item of SkinKit has a description.

On the way it takes the README's pictures from the README's steps
(skinkit_panel.png, compare.png in the output folder). Run by
tests/ui/run_ui_test.sh; exits non-zero on failure.
"""

import os
import sys

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import layout_fit  # noqa: E402
from ui_harness import check, screenshot, start, view3d, window  # noqa: E402

state = {}


def properties(context):
    for area in window().screen.areas:
        if area.type == 'PROPERTIES':
            area.spaces[0].context = context


def select(obj):
    for o in bpy.context.view_layer.objects:
        o.select_set(o == obj)
    bpy.context.view_layer.objects.active = obj


def fits(what, panels):
    """The recorded draws since the last call: each of `panels` drawn, no
    text cut off."""
    problems, seen = layout_fit.problems()
    for p in problems:
        print("  cut off (%s): %s" % (what, p))
    check(not problems, "%s: %d text(s) cut off, e.g. %s" % (what, len(problems),
                                                            problems[0] if problems else ""))
    missing = [p for p in panels if p not in seen]
    check(not missing, "%s: panel(s) not drawn: %s" % (what, missing))
    return problems


def reopen(idnames):
    """Registers panels again without DEFAULT_CLOSED, as if the user had
    opened them (3.4 has no API to open a panel); only before they are first
    drawn, as a region keeps a panel's closed state."""
    for idname in idnames:
        cls = getattr(bpy.types, idname)
        bpy.utils.unregister_class(cls)
        cls.bl_options = set(cls.bl_options) - {'DEFAULT_CLOSED'}
        bpy.utils.register_class(cls)
    layout_fit.install()


OPENED = {}


def open_panel(idname):
    """A panel already drawn closed, opened: the same panel under a new name,
    without DEFAULT_CLOSED, drawn in its place (the closed one unregistered
    until close_panel); its draws are recorded under the original name."""
    original = getattr(bpy.types, idname)
    opened = type(idname + "_opened", (original,), {
        "bl_idname": idname + "_opened",
        "bl_options": set(original.bl_options) - {'DEFAULT_CLOSED'}})
    bpy.utils.unregister_class(original)
    bpy.utils.register_class(opened)
    OPENED[idname] = (original, opened)


def close_panel(idname):
    """The panel open_panel opened, closed again: the original back."""
    original, opened = OPENED.pop(idname)
    bpy.utils.unregister_class(opened)
    bpy.utils.register_class(original)


class SKINKIT_PT_fit_selftest(bpy.types.Panel):
    """Texts that cannot fit, and rows of the Compare panel as 3.4 drew them
    before at this width ("Side ...", "Show Heat in Vie...", "Distance: max
    ... mean 0...." cut off; the rest whole)."""
    bl_label = "Fit Self-test"
    bl_idname = "SKINKIT_PT_fit_selftest"
    bl_space_type = 'PROPERTIES'
    bl_region_type = 'WINDOW'
    bl_context = "modifier"

    def draw(self, context):
        layout = self.layout
        s = context.object.skinkit
        layout.label(text="Short label")
        layout.label(text="A label far too long for the default Properties width, surely")
        row = layout.row(align=True)
        row.operator("skinkit.bind", text="Bind the Mesh to Its Armature Now")
        row.operator("skinkit.auto_weights", text="Compute Automatic Weights")
        # The old Compare panel's rows.
        row = layout.row(align=True)
        row.prop(s, "compare_style", text="")
        row.prop(s, "compare_color", text="")
        row = layout.row(align=True)
        row.prop(s, "compare_side_by_side")
        row.prop(s, "compare_offset", text="")
        layout.prop(s, "compare_heat")
        row = layout.row(align=True)
        row.prop(s, "compare_auto_range")
        row.prop(s, "compare_range")
        layout.label(text="Volume Dual Quat: -0.72%")
        layout.label(text="Distance: max 0.1815 (8.73% of size), mean 0.05037")
        row = layout.row(align=True)
        row.operator("skinkit.compare_select", icon='RESTRICT_SELECT_OFF')
        row.operator("skinkit.compare_show_heat", icon='SHADING_SOLID')


SELFTEST_CUT = ("A label far too long", "Bind the Mesh", "Compute Automatic", "Side by Side",
                "Distance: max", "Show Heat in Viewport")
SELFTEST_WHOLE = ("Short label", "No Overlay", "Heat Map", "Auto Range", "Range",
                  "Volume Dual Quat", "Select Most Affected")


def refused(operator):
    """The error an operator reports (bpy.ops raises it), or '' if it ran."""
    try:
        result = operator()
    except RuntimeError as e:
        return str(e)
    return "" if result == {'FINISHED'} else "cancelled without a message"


def descriptions():
    """Every SkinKit setting, enum item and operator option without a
    description (the bake's own operators belong to its panel's work)."""
    missing = []
    from skinkit.blender.ui import props
    groups = [(cls.bl_rna, {"name"}) for cls in props.CLASSES]  # a group's name: its label
    for name in dir(bpy.ops.skinkit):
        if name == "bake_ik" or not name.startswith("bake"):
            groups.append((getattr(bpy.ops.skinkit, name).get_rna_type(), set()))
    for rna, skip in groups:
        for prop in rna.properties:
            if prop.identifier == "rna_type" or prop.identifier in skip:
                continue
            if not prop.description.strip():
                missing.append("%s.%s" % (rna.identifier, prop.identifier))
            for item in getattr(prop, "enum_items", []):
                if not item.description.strip():
                    missing.append("%s.%s: %s" % (rna.identifier, prop.identifier, item.name))
    return missing


def steps(n):
    win = window()
    scene = bpy.context.scene
    obj = bpy.data.objects["Forearm"]
    arm = bpy.data.objects["Armature"]
    if n == 1:
        # Compact by default: sub-panels closed, the no-armature panel closed.
        for idname in ("SKINKIT_PT_compare", "SKINKIT_PT_correctives", "SKINKIT_PT_skinning_none"):
            check('DEFAULT_CLOSED' in getattr(bpy.types, idname).bl_options,
                  "%s is not closed by default" % idname)
        missing = descriptions()
        check(not missing, "%d without a description, e.g. %s" % (len(missing), missing[:5]))
        # The user opens Compare (the README's step 4) and, later, Correctives.
        reopen(["SKINKIT_PT_compare", "SKINKIT_PT_skinning_none"])
        correctives = bpy.types.SKINKIT_PT_correctives  # again after Compare, as at startup
        bpy.utils.unregister_class(correctives)
        bpy.utils.register_class(correctives)
        bpy.utils.register_class(SKINKIT_PT_fit_selftest)
        layout_fit.install()
        layout_fit.install_dialog(bpy.types.SKINKIT_OT_auto_weights, 320)
        select(obj)  # README "First use": 1. select Forearm
        scene.frame_set(1)
        return 1.0
    if n == 2:
        properties('MODIFIER')
        return 1.0
    if n == 3:
        # The checker catches what cannot fit, and only that.
        problems, seen = layout_fit.problems()
        ours = [p for p in problems if p.startswith("SKINKIT_PT_fit_selftest")]
        for text in SELFTEST_CUT:
            check(any("'%s" % text in p for p in ours), "the checker missed '%s...'" % text)
        for text in SELFTEST_WHOLE:
            check(not any("'%s" % text in p for p in ours),
                  "the checker flags '%s', which 3.4 draws whole" % text)
        print("self-test: %d cut-off texts found: %s" % (len(ours), ours))
        screenshot("selftest")
        bpy.utils.unregister_class(SKINKIT_PT_fit_selftest)
        rest = [p for p in problems if p not in ours]
        check(not rest and "SKINKIT_PT_skinning" in seen, "unbound: %r" % rest)
        area = next(a for a in win.screen.areas if a.type == 'PROPERTIES')
        print("Properties editor: %d px wide, scale %.3f" % (area.width, layout_fit.ui_scale()))
        check(area.width == 333, "the Properties editor is %d px wide, not the factory 333"
              % area.width)
        # README "First use": 2. Bind. 3. Linear Blend; scrub (frame 24).
        with bpy.context.temp_override(window=win, object=obj, active_object=obj):
            check(bpy.ops.skinkit.bind() == {'FINISHED'}, "bind failed")
        obj.skinkit.method = 'LBS'
        scene.frame_set(24)
        area = view3d()  # 1. ... frame it (View > Frame Selected)
        region = next(r for r in area.regions if r.type == 'WINDOW')
        with bpy.context.temp_override(window=win, area=area, region=region):
            bpy.ops.view3d.view_selected()
        return 1.5
    if n == 4:
        screenshot("skinkit_panel")
        fits("bound", ["SKINKIT_PT_skinning"])
        # 4. Tick Compare (With: Dual Quaternion), hide the
        # Armature (its bones show through the collapsed waist), Show Heat.
        arm.hide_set(True)
        obj.skinkit.compare = True
        obj.skinkit.compare_method = 'DQS'
        area = view3d()
        with bpy.context.temp_override(window=win, area=area, screen=win.screen, object=obj,
                                       active_object=obj):
            check(bpy.ops.skinkit.compare_show_heat() == {'FINISHED'}, "Show Heat failed")
        return 1.5
    if n == 5:
        screenshot("compare")
        fits("bound, comparing", ["SKINKIT_PT_skinning", "SKINKIT_PT_compare"])
        arm.hide_set(False)
        obj.skinkit.compare_style = 'WIRE'
        return 1.0
    if n == 6:
        fits("wireframe overlay", ["SKINKIT_PT_compare"])
        # A mesh with no armature: one closed line.
        mesh = bpy.data.meshes.new("Plain")
        mesh.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [], [(0, 1, 2)])
        plain = bpy.data.objects.new("Plain", mesh)
        scene.collection.objects.link(plain)
        select(plain)
        return 1.0
    if n == 7:
        fits("mesh without armature", ["SKINKIT_PT_skinning_none"])
        check("SKINKIT_PT_skinning" not in layout_fit.last_seen,
              "the full SkinKit panel is drawn on a mesh without an armature")
        select(obj)
        obj.skinkit.compare_style = 'TRANSLUCENT'
        obj.skinkit.compare_side_by_side = True
        obj.skinkit.compare_heat = 'STRESS'
        obj.skinkit.compare_auto_range = False
        obj.skinkit.method = 'BLEND'
        return 1.0
    if n == 8:
        fits("Blend, compare options", ["SKINKIT_PT_skinning", "SKINKIT_PT_compare"])
        obj.skinkit.method = 'COR'
        obj.skinkit.compare = False
        return 1.0
    if n == 9:
        fits("Center of Rotation", ["SKINKIT_PT_skinning"])
        obj.skinkit.method = 'DQS'
        open_panel("SKINKIT_PT_correctives")
        # Sculpt for Pose: the copy is active, with its own panel.
        with bpy.context.temp_override(window=win, object=obj, active_object=obj):
            check(bpy.ops.skinkit.corrective_sculpt() == {'FINISHED'}, "Sculpt failed")
        state["copy"] = obj.skinkit.corrective_sculpt
        check(bpy.context.view_layer.objects.active == state["copy"], "the copy is not active")
        return 1.0
    if n == 10:
        screenshot("sculpt_copy")
        fits("sculpt copy", ["SKINKIT_PT_corrective_sculpt"])
        copy = state["copy"]
        ctx = dict(window=win, object=copy, active_object=copy)
        with bpy.context.temp_override(**ctx):
            message = refused(bpy.ops.skinkit.corrective_apply)
            check("Nothing is sculpted" in message,
                  "Apply on an unsculpted copy did not refuse: %r" % message)
            check(len(obj.skinkit.correctives) == 0, "Apply made an empty corrective")
            check(bpy.ops.skinkit.corrective_back() == {'FINISHED'}, "Back to Rig failed")
        check(bpy.context.view_layer.objects.active == obj, "Back to Rig left the copy active")
        return 1.0
    if n == 11:
        screenshot("sculpt_pending")
        fits("sculpt pending", ["SKINKIT_PT_skinning", "SKINKIT_PT_correctives"])
        copy = state["copy"]
        copy.data.vertices[0].co.x += 0.05  # a stroke
        with bpy.context.temp_override(window=win, object=obj, active_object=obj):
            check(bpy.ops.skinkit.corrective_apply() == {'FINISHED'}, "Apply failed")
        check(bpy.context.view_layer.objects.active == obj and obj.select_get(),
              "the rigged mesh is not selected after Apply")
        check(len(obj.skinkit.correctives) == 1, "no corrective after Apply")
        with bpy.context.temp_override(window=win, object=obj, active_object=obj):
            check(bpy.ops.skinkit.corrective_sculpt() == {'FINISHED'}, "Sculpt failed")
        copy = obj.skinkit.corrective_sculpt
        name = copy.name
        with bpy.context.temp_override(window=win, object=copy, active_object=copy):
            check(bpy.ops.skinkit.corrective_cancel() == {'FINISHED'}, "Cancel failed")
        check(name not in bpy.data.objects and obj.skinkit.corrective_sculpt is None,
              "Cancel left the copy")
        check(bpy.context.view_layer.objects.active == obj, "Cancel left the mesh unselected")
        return 1.0
    if n == 12:
        fits("a corrective", ["SKINKIT_PT_skinning", "SKINKIT_PT_correctives"])
        close_panel("SKINKIT_PT_correctives")
        # IK "+" from Object Mode: from the active bone, named after it.
        select(arm)
        arm.data.bones.active = arm.data.bones["Wrist"]
        return 1.0
    if n == 13:
        properties('DATA')
        with bpy.context.temp_override(window=win, object=arm, active_object=arm):
            check(bpy.ops.skinkit.ik_chain_add() == {'FINISHED'}, "IK + failed in Object Mode")
            chains = arm.skinkit.ik_chains
            check(len(chains) == 1 and chains[0].name == "Wrist"
                  and (chains[0].upper, chains[0].lower) == ("Forearm", "Wrist"),
                  "IK + made %r" % [(c.name, c.upper, c.lower) for c in chains])
            arm.data.bones.active = arm.data.bones["Forearm"]  # no parent: a message
            message = refused(bpy.ops.skinkit.ik_chain_add)
            check("no parent" in message and len(chains) == 1,
                  "IK + on a bone without a parent: %r, %d chains" % (message, len(chains)))
        return 1.0
    if n == 14:
        screenshot("ik")
        fits("IK", ["SKINKIT_PT_ik"])
        # Automatic Weights on a mesh with weights: a dialog with the options.
        select(obj)
        return 1.0
    if n == 15:
        properties('MODIFIER')
        return 1.0
    if n == 16:
        layout_fit.problems()
        area = next(a for a in win.screen.areas if a.type == 'PROPERTIES')
        region = next(r for r in area.regions if r.type == 'WINDOW')
        with bpy.context.temp_override(window=win, area=area, region=region, object=obj,
                                       active_object=obj):
            result = bpy.ops.skinkit.auto_weights('INVOKE_DEFAULT')
        check(result == {'RUNNING_MODAL'},
              "Automatic Weights on a weighted mesh ran without asking: %r" % result)
        return 1.0
    if n == 17:
        screenshot("auto_weights_dialog")
        fits("Automatic Weights dialog", ["SKINKIT_OT_auto_weights"])
    return None


start(steps)
