# SPDX-License-Identifier: GPL-3.0-or-later
"""Settings and binding are saved with the .blend; reopening restores the
live deformer without user action, and unbinding afterwards restores the
original stack."""

import os
import sys

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import harness  # noqa: E402


def test_save_and_reload_restores_the_live_deformer():
    harness.open_fixture("03_humanoid")
    obj = bpy.data.objects["Body"]
    scene = bpy.context.scene
    truth = harness.armature_modifier_truth(obj, True, [15, 30])
    original_stack = [(m.name, m.type, m.show_viewport, m.show_render) for m in obj.modifiers]
    harness.bind(obj)
    obj.skinkit.method = 'DQS'
    bones = [b.name for b in obj.skinkit.bones]
    scene.frame_set(15)
    at_15 = harness.evaluated_positions(obj)
    path = harness.temp_blend("reload")
    bpy.ops.wm.save_as_mainfile(filepath=path)

    harness.factory_reset()
    assert "Body" not in bpy.data.objects
    bpy.ops.wm.open_mainfile(filepath=path)
    obj = bpy.data.objects["Body"]
    s = obj.skinkit
    assert s.bound and s.method == 'DQS' and s.armature.name == "Armature"
    assert [b.name for b in s.bones] == bones
    assert bpy.context.scene.frame_current == 15
    np.testing.assert_allclose(harness.evaluated_positions(obj), at_15, atol=1e-6)
    diag = harness.bbox_diagonal(harness.rest_positions(obj))
    for f in (15, 30):
        bpy.context.scene.frame_set(f)
        err = np.linalg.norm(harness.evaluated_positions(obj) - truth[f], axis=1).max() / diag
        assert err < 1e-4, (f, err)

    bpy.context.view_layer.objects.active = obj
    assert bpy.ops.skinkit.unbind() == {'FINISHED'}
    assert [(m.name, m.type, m.show_viewport, m.show_render) for m in obj.modifiers] == original_stack


def test_undo_keeps_the_deformer_working():
    harness.open_fixture("01_bend_tube")
    obj = bpy.data.objects["Tube"]
    harness.bind(obj)
    bpy.context.scene.frame_set(20)
    posed = harness.evaluated_positions(obj)
    from skinkit.blender.deformer import handlers
    handlers.on_undo()  # what undo_post runs: caches dropped and rebuilt
    bpy.context.scene.frame_set(1)
    bpy.context.scene.frame_set(20)
    np.testing.assert_allclose(harness.evaluated_positions(obj), posed, atol=1e-6)


harness.run(globals())
