# SPDX-License-Identifier: GPL-3.0-or-later
"""In the real Blender window (Xvfb, software OpenGL): bind from the Modifier
tab's context, scrub, and check the viewport pictures. Run by
tests/ui/run_ui_test.sh; exits non-zero on failure.

Checks: the SkinKit panel draws without error, binding works from the window,
the viewport shows the mesh deformed at a bent frame (pixels change against
the rest frame), switching to DQS changes the picture again, and undo/redo
of the bind restore the stack and the live deformer.
"""

import os
import sys

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from ui_harness import changed_fraction, check, screenshot, start, window  # noqa: E402

state = {"draws": 0}


def steps(n):
    win = window()
    obj = bpy.data.objects["Tube"]
    scene = bpy.context.scene
    if n == 1:
        from skinkit.blender.ui import panel
        original = panel.SKINKIT_PT_skinning.draw

        def counting_draw(self, context):
            state["draws"] += 1
            original(self, context)
        panel.SKINKIT_PT_skinning.draw = counting_draw
        for o in bpy.context.view_layer.objects:
            o.select_set(o == obj)
        bpy.context.view_layer.objects.active = obj
        scene.frame_set(1)
        return 0.5
    if n == 2:
        for area in win.screen.areas:
            if area.type == 'PROPERTIES':
                area.spaces[0].context = 'MODIFIER'
            if area.type == 'VIEW_3D':
                for region in area.regions:
                    if region.type == 'WINDOW':
                        with bpy.context.temp_override(window=win, area=area, region=region):
                            bpy.ops.view3d.view_selected()
        return 0.5
    if n == 3:
        check(state["draws"] > 0, "the SkinKit panel was not drawn in the Modifier tab")
        screenshot("rest")
        with bpy.context.temp_override(window=win):
            bpy.ops.ed.undo_push(message="Before bind")
        with bpy.context.temp_override(window=win, object=obj, active_object=obj):
            check(bpy.ops.skinkit.bind() == {'FINISHED'}, "bind from the window failed")
        # An operator run from a script does not push its own undo step (a click
        # does); push it as the button would.
        with bpy.context.temp_override(window=win):
            bpy.ops.ed.undo_push(message="Bind")
        scene.frame_set(1)
        return 0.5
    if n == 4:
        screenshot("bound_frame1")
        scene.frame_set(24)
        return 0.5
    if n == 5:
        screenshot("lbs_frame24")
        obj.skinkit.method = 'DQS'
        return 0.5
    if n == 6:
        screenshot("dqs_frame24")
        # Binding alone changes nothing on screen at the fixture's first frame
        # (SkinKit reproduces the Armature modifier), the bend does.
        check(changed_fraction("rest", "bound_frame1") < 0.002,
              "binding changed the picture at frame 1: %.4f" % changed_fraction("rest", "bound_frame1"))
        check(changed_fraction("bound_frame1", "lbs_frame24") > 0.01,
              "scrubbing to the bent frame did not change the viewport")
        check(changed_fraction("lbs_frame24", "dqs_frame24") > 0.0005,
              "switching LBS to DQS did not change the viewport")
        print("viewport change: bind %.4f, bend %.4f, LBS->DQS %.4f" % (
            changed_fraction("rest", "bound_frame1"), changed_fraction("bound_frame1", "lbs_frame24"),
            changed_fraction("lbs_frame24", "dqs_frame24")))
        # Undo the bind in the real window: the stack is as before, the
        # Armature modifier deforms again; redo binds again, live.
        with bpy.context.temp_override(window=win):
            bpy.ops.ed.undo()
        return 0.5
    if n == 7:
        obj = bpy.data.objects["Tube"]  # undo reloads data: look the object up again
        mods = [(m.type, m.show_viewport) for m in obj.modifiers]
        check(not obj.skinkit.bound, "undo did not undo the bind")
        check(mods == [('ARMATURE', True)], "undo left the modifier stack as %r" % mods)
        with bpy.context.temp_override(window=win):
            bpy.ops.ed.redo()
        bpy.context.scene.frame_set(12)  # undo/redo replace the scene too
        return 0.5
    if n == 8:
        obj = bpy.data.objects["Tube"]
        check(obj.skinkit.bound, "redo did not bind again")
        depsgraph = bpy.context.evaluated_depsgraph_get()
        mesh = obj.evaluated_get(depsgraph).data
        co = np.empty(len(mesh.vertices) * 3, dtype=np.float32)
        mesh.vertices.foreach_get("co", co)
        rest = np.empty_like(co)
        obj.data.vertices.foreach_get("co", rest)
        check(np.abs(co - rest).max() > 0.3, "after redo the deformer does not follow the frame")
    return None


start(steps)
