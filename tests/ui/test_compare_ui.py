# SPDX-License-Identifier: GPL-3.0-or-later
"""Compare in the real Blender window (Xvfb, software OpenGL), on the
twisting forearm: bind, turn Compare on (LBS against DQS, Difference heat
map), show the heat in the viewport, and check the pictures: at the rest
frame no hot colour anywhere, at the twisted frame hot colours where the two
methods differ; the overlay is drawn in its own colour. Run by
tests/ui/run_ui_test.sh; exits non-zero on failure.
"""

import os
import sys

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from ui_harness import OUT, check, screenshot, start, view3d, viewport_pixels, window  # noqa: E402

state = {}


def fraction(name, test):
    p = viewport_pixels(name)
    return float(test(p[..., 0], p[..., 1], p[..., 2]).mean())


def hot(r, g, b):  # the heat map's warm end (yellow to red), lit or not
    return (r > 0.35) & (r > 2.0 * b) & (g < 1.2 * r)


def overlay(r, g, b):  # the overlay colour chosen below: pure green
    return (g > 0.35) & (g > 2.0 * r) & (g > 2.0 * b)


def steps(n):
    win = window()
    obj = bpy.data.objects["Forearm"]
    scene = bpy.context.scene
    if n == 1:
        for o in bpy.context.view_layer.objects:
            o.select_set(o == obj)
        bpy.context.view_layer.objects.active = obj
        scene.frame_set(1)
        return 0.5
    if n == 2:
        for area in win.screen.areas:
            if area.type == 'PROPERTIES':
                area.spaces[0].context = 'MODIFIER'
        with bpy.context.temp_override(window=win, object=obj, active_object=obj):
            check(bpy.ops.skinkit.bind() == {'FINISHED'}, "bind from the window failed")
        s = obj.skinkit
        s.method = 'LBS'
        s.compare_method = 'DQS'
        s.compare_color = (0.0, 1.0, 0.0, 1.0)
        s.compare = True  # what ticking the Compare header does
        s.compare_style = 'NONE'  # the heat map alone first
        s.compare_heat = 'DIFFERENCE'
        s.compare_auto_range = False  # a user range: everything past 2.5 cm is hot
        s.compare_range = 0.025
        bpy.data.objects["Armature"].hide_set(True)  # bones would cover the twisted middle
        area = view3d()
        with bpy.context.temp_override(window=win, area=area, screen=win.screen, object=obj,
                                       active_object=obj):
            check(bpy.ops.skinkit.compare_show_heat() == {'FINISHED'}, "Show Heat failed")
        for region in area.regions:
            if region.type == 'WINDOW':
                with bpy.context.temp_override(window=win, area=area, region=region):
                    bpy.ops.view3d.view_selected()
        check(area.spaces[0].shading.color_type == 'VERTEX', "the viewport is not in Attribute colour")
        obj.select_set(False)  # no orange selection outline in the pictures (still active)
        return 0.5
    if n == 3:
        screenshot("compare_rest")
        scene.frame_set(24)
        return 0.5
    if n == 4:
        screenshot("compare_twisted")
        obj.skinkit.compare_style = 'WIRE'
        return 0.5
    if n == 5:
        screenshot("compare_overlay")
        rest_hot, twisted_hot = fraction("compare_rest", hot), fraction("compare_twisted", hot)
        rest_overlay, twisted_overlay = (fraction("compare_rest", overlay),
                                         fraction("compare_overlay", overlay))
        print("hot pixels: rest %.4f, twisted %.4f; overlay pixels: rest %.4f, twisted %.4f"
              % (rest_hot, twisted_hot, rest_overlay, twisted_overlay))
        # (The viewport's red X axis counts as warm in both pictures.)
        check(rest_hot < 0.001, "warm colours at the rest frame: %.4f" % rest_hot)
        check(twisted_hot > rest_hot + 0.005,
              "no warm colours where LBS and DQS differ: %.4f" % twisted_hot)
        check(rest_overlay < 0.0005, "overlay colour without an overlay: %.4f" % rest_overlay)
        check(twisted_overlay > 0.005, "the overlay is not drawn: %.4f" % twisted_overlay)
        fig = __import__("skinkit.blender.features.compare.compare", fromlist=["figures"]).figures.get(obj.name)
        check(fig is not None and fig.max_distance > 0.01, "no live figures in the panel")
        # A bake from the window runs modal (progress, Esc cancels) and ends with the file.
        state["bake"] = os.path.join(OUT, "forearm.pc2")
        # The bake has ended when its modal handler returns anything but
        # RUNNING_MODAL / PASS_THROUGH (finished, failed or cancelled): wait
        # for that, not for a time.
        from skinkit.blender.features.bake import ui as operators
        modal = operators.SKINKIT_OT_bake.modal

        def recording_modal(self, context, event):
            result = modal(self, context, event)
            if not result & {'RUNNING_MODAL', 'PASS_THROUGH'}:
                state["ended"] = result
            return result
        operators.SKINKIT_OT_bake.modal = recording_modal
        area = view3d()
        with bpy.context.temp_override(window=win, area=area, screen=win.screen, object=obj,
                                       active_object=obj, selected_objects=[obj]):
            result = bpy.ops.skinkit.bake(filepath=state["bake"])
        check(result == {'RUNNING_MODAL'}, "the bake did not run modal in the window: %r" % result)
        return 0.2 if result == {'RUNNING_MODAL'} else None
    if n >= 6:
        if "ended" not in state:
            return 0.2  # ctest's TIMEOUT is the only clock
        check(state["ended"] == {'FINISHED'}, "the modal bake ended with %r" % state["ended"])
        check(os.path.exists(state["bake"]), "the modal bake wrote no file")
        check(not [f for f in os.listdir(OUT) if ".part" in f], "a partial file was left")
    return None


start(steps)
