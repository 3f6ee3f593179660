# SPDX-License-Identifier: GPL-3.0-or-later
"""Changes made after binding: the rest pose edited, Deform toggled, B-Bone
segments changed (SkinKit follows, as the Armature modifier does); the
modifiers renamed (Unbind still restores); SkinKit's modifier removed or the
mesh shared (a clear message, the mesh at rest)."""

import os
import sys

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import harness  # noqa: E402

from skinkit.blender.deformer import live  # noqa: E402


def bound_tube(frame=18):
    harness.open_fixture("01_bend_tube")
    obj = bpy.data.objects["Tube"]
    assert harness.bind(obj) == {'FINISHED'}
    bpy.context.scene.frame_set(frame)
    return obj, bpy.data.objects["Armature"]


def assert_matches_blender(obj):
    got = harness.evaluated_positions(obj)
    assert live.status(obj) == "", live.status(obj)
    np.testing.assert_allclose(got, harness.armature_modifier_now(obj), atol=1e-5)
    return got


def test_rest_pose_edited_in_edit_mode_is_followed():
    obj, arm = bound_tube()
    before = harness.evaluated_positions(obj)
    harness.select_only(arm)
    bpy.ops.object.mode_set(mode='EDIT')
    arm.data.edit_bones["Lower"].head.y += 0.3  # move the elbow in the rest pose
    bpy.ops.object.mode_set(mode='OBJECT')
    bpy.context.view_layer.update()
    after = assert_matches_blender(obj)
    assert np.abs(after - before).max() > 0.05


def test_deform_turned_off_on_a_bound_bone_is_followed():
    obj, arm = bound_tube()
    arm.data.bones["Lower"].use_deform = False
    bpy.context.view_layer.update()
    assert_matches_blender(obj)
    for method in ('LBS', 'DQS'):
        obj.skinkit.method = method
        assert_matches_blender(obj)


def test_bbone_segments_changed_after_binding_are_followed():
    obj, arm = bound_tube()
    arm.data.bones["Lower"].bbone_segments = 6
    arm.pose.bones["Lower"].bbone_curveinx = 0.4
    bpy.context.view_layer.update()
    assert_matches_blender(obj)


def test_bbone_rest_shape_edited_after_binding_is_followed():
    obj, arm = bound_tube()
    harness.select_only(arm)
    bpy.ops.object.mode_set(mode='EDIT')
    arm.data.edit_bones["Lower"].bbone_segments = 4
    bpy.ops.object.mode_set(mode='OBJECT')
    bpy.context.view_layer.update()
    assert_matches_blender(obj)
    bpy.ops.object.mode_set(mode='EDIT')
    arm.data.edit_bones["Lower"].bbone_curveinx = 0.5  # rest curve: only the segments change
    arm.data.edit_bones["Lower"].bbone_easein = 2.0
    bpy.ops.object.mode_set(mode='OBJECT')
    bpy.context.view_layer.update()
    assert_matches_blender(obj)


def test_bbones_with_shape_keys_split_on_the_keyed_shape():
    harness.open_fixture("01_bend_tube")
    obj = bpy.data.objects["Tube"]
    arm = bpy.data.objects["Armature"]
    arm.data.bones["Lower"].bbone_segments = 5
    # Moves vertices along the bone: other segments take them.
    slide, _ = harness.add_shape_key(obj, "Slide", lambda co: co + np.float32([0.0, 0.0, 0.25]))
    for frame, value in ((1, 0.0), (24, 1.0)):
        slide.value = value
        slide.keyframe_insert("value", frame=frame)
    worst = harness.max_errors(obj, [1, 12, 24])
    assert worst["LBS"] < 1e-5 and worst["DQS"] < 1e-4, worst


def test_unbind_restores_renamed_modifiers():
    obj, _ = bound_tube()
    obj.modifiers[obj.skinkit.armature_modifier].name = "MyArmature"
    obj.modifiers[obj.skinkit.deformer_modifier].name = "MySkinKit"
    harness.select_only(obj)
    assert bpy.ops.skinkit.unbind() == {'FINISHED'}
    assert [(m.name, m.type, m.show_viewport, m.show_render) for m in obj.modifiers] == [
        ("MyArmature", 'ARMATURE', True, True)]


def test_deformer_removed_gives_a_message_and_rest():
    obj, _ = bound_tube()
    obj.modifiers.remove(obj.modifiers[obj.skinkit.deformer_modifier])
    bpy.context.scene.frame_set(10)
    harness.assert_status(obj, "SkinKit's modifier on 'Tube' was removed or applied. Unbind to "
                               "restore the Armature modifier, or Rebind.")
    # The Armature modifier SkinKit keeps deforms nothing: the mesh is at rest.
    np.testing.assert_allclose(harness.evaluated_positions(obj), harness.rest_positions(obj),
                               atol=1e-6)
    harness.select_only(obj)
    assert bpy.ops.skinkit.unbind() == {'FINISHED'}  # and cleans up
    assert [(m.type, m.show_viewport, m.use_vertex_groups) for m in obj.modifiers] == \
        [('ARMATURE', True, True)]
    assert not any(o.get("skinkit_tag") for o in bpy.data.objects)


def test_mesh_shared_after_binding_deforms_each_object():
    obj, _ = bound_tube()
    twin = obj.copy()  # a linked duplicate: same mesh data, same binding, same carrier
    bpy.context.scene.collection.objects.link(twin)
    twin.location.x += 2.0
    twin.rotation_euler.z = 0.5
    bpy.context.view_layer.update()
    assert twin.skinkit.carrier != obj.skinkit.carrier  # it got its own
    for o in (obj, twin):
        assert live.status(o) == "", live.status(o)
        np.testing.assert_allclose(harness.evaluated_positions(o), harness.armature_modifier_now(o),
                                   atol=1e-5)


def test_bone_rename_is_noticed_on_the_next_frames_too():
    obj, arm = bound_tube()
    arm.data.bones["Lower"].name = "Renamed"
    bpy.context.view_layer.update()
    for f in (5, 6):
        bpy.context.scene.frame_set(f)  # frame changes alone do not heal it
        harness.assert_status(obj, "Bone 'Lower' is missing from armature 'Armature' (renamed or "
                                   "deleted). Press Rebind to bind the current bones, or undo.")
        np.testing.assert_allclose(harness.evaluated_positions(obj), harness.rest_positions(obj),
                                   atol=1e-6)


harness.run(globals())
