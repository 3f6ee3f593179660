# SPDX-License-Identifier: GPL-3.0-or-later
"""Bind/unbind round trip, live update on frame change, while posing and when
the armature moves, method switch, and the per-frame path's bookkeeping."""

import os
import sys

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import harness  # noqa: E402

from skinkit.blender import compat  # noqa: E402
from skinkit.blender.data import stack  # noqa: E402
from skinkit.blender.deformer import live  # noqa: E402


def stack_state(obj):
    return [(m.name, m.type, m.show_viewport, m.show_render) for m in obj.modifiers]


def open_tube():
    harness.open_fixture("01_bend_tube")
    return bpy.data.objects["Tube"], bpy.data.objects["Armature"]


def test_bind_keeps_the_armature_modifier_deforming_nothing_and_adds_deformer_after_it():
    obj, arm = open_tube()
    before = stack_state(obj)
    assert harness.bind(obj) == {'FINISHED'}
    s = obj.skinkit
    assert s.bound and s.armature == arm
    assert [b.name for b in s.bones] == ["Upper", "Lower"]
    mods = list(obj.modifiers)
    names = [m.name for m in mods]
    arm_index = names.index(s.armature_modifier)
    assert mods[arm_index].type == 'ARMATURE'
    # On as it was (Blender keeps evaluating the rig for it), deforming nothing.
    assert mods[arm_index].show_viewport and mods[arm_index].show_render
    assert not mods[arm_index].use_vertex_groups and not mods[arm_index].use_bone_envelopes
    assert mods[arm_index + 1].name == s.deformer_modifier and mods[arm_index + 1].type == 'NODES'
    assert len(mods) == len(before) + 1
    assert stack.carrier_of(mods[arm_index + 1]) == s.carrier is not None
    assert s.carrier.name not in bpy.context.scene.objects  # SkinKit's own, in no scene
    assert obj.data.attributes.get(stack.ATTRIBUTE) is None  # the user's mesh is not written


def test_unbind_restores_exactly_what_was_there():
    obj, _ = open_tube()
    bpy.context.scene.frame_set(12)
    before_stack = stack_state(obj)
    before_attrs = sorted(a.name for a in obj.data.attributes)
    before_groups = len(bpy.data.node_groups)
    truth = harness.evaluated_positions(obj)
    rest = harness.rest_positions(obj)
    harness.bind(obj)
    obj.skinkit.method = 'DQS'
    bpy.context.scene.frame_set(20)
    assert bpy.ops.skinkit.unbind() == {'FINISHED'}
    bpy.context.scene.frame_set(12)
    assert stack_state(obj) == before_stack
    assert sorted(a.name for a in obj.data.attributes) == before_attrs
    assert len(bpy.data.node_groups) == before_groups
    assert not obj.skinkit.bound and len(obj.skinkit.bones) == 0
    np.testing.assert_array_equal(harness.rest_positions(obj), rest)  # rest never written
    np.testing.assert_allclose(harness.evaluated_positions(obj), truth, atol=1e-6)


def test_live_update_on_frame_change_and_method_switch():
    obj, _ = open_tube()
    harness.bind(obj)
    scene = bpy.context.scene
    scene.frame_set(1)
    p1 = harness.evaluated_positions(obj)
    scene.frame_set(24)
    p24_lbs = harness.evaluated_positions(obj)
    assert np.abs(p24_lbs - p1).max() > 0.5, "frame change must update the deformation"
    obj.skinkit.method = 'DQS'
    p24_dqs = harness.evaluated_positions(obj)
    assert np.abs(p24_dqs - p24_lbs).max() > 1e-3, "switching method must update live"
    obj.skinkit.method = 'LBS'
    np.testing.assert_allclose(harness.evaluated_positions(obj), p24_lbs, atol=1e-6)


def test_posing_a_bone_updates_without_a_frame_change():
    obj, arm = open_tube()
    harness.bind(obj)
    scene = bpy.context.scene
    scene.frame_set(1)
    arm.animation_data_clear()  # a pose set by hand, as when posing in the viewport
    before = harness.evaluated_positions(obj)
    pb = arm.pose.bones["Lower"]
    pb.rotation_mode = 'QUATERNION'
    pb.rotation_quaternion = (0.7071068, 0.7071068, 0.0, 0.0)
    bpy.context.view_layer.update()  # runs depsgraph_update_post, as the viewport does
    after = harness.evaluated_positions(obj)
    assert np.abs(after - before).max() > 0.3
    # Same as Blender's modifier for the same pose.
    np.testing.assert_allclose(after, harness.armature_modifier_now(obj), atol=1e-5)


def test_moving_the_armature_object_updates():
    # The Armature modifier skins in armature space: moving an (unparented)
    # armature moves the bones' pivots relative to the mesh, so a posed mesh
    # deforms differently, and SkinKit must follow the same rule live.
    obj, arm = open_tube()
    obj.parent = None
    harness.bind(obj)
    bpy.context.scene.frame_set(10)
    before = harness.evaluated_positions(obj)
    arm.animation_data_clear()
    arm.location.y += 0.5
    arm.rotation_euler.z += 0.3
    bpy.context.view_layer.update()
    after = harness.evaluated_positions(obj)
    assert np.abs(after - before).max() > 0.05
    np.testing.assert_allclose(after, harness.armature_modifier_now(obj), atol=1e-5)


def test_no_update_when_nothing_changed():
    obj, _ = open_tube()
    harness.bind(obj)
    scene = bpy.context.scene
    scene.frame_set(5)
    harness.evaluated_positions(obj)
    cache = live._caches[obj.name]
    state = cache.last_state
    bpy.context.view_layer.update()
    harness.evaluated_positions(obj)  # our own write fed back into depsgraph_update_post
    assert cache.last_state is state, "an update with an unchanged pose must not deform again"
    assert live._caches[obj.name] is cache, "the cache must survive frames"


def test_bind_refuses_without_armature_modifier_and_changes_nothing():
    obj, _ = open_tube()
    mod = next(m for m in obj.modifiers if m.type == 'ARMATURE')
    obj.modifiers.remove(mod)
    before = stack_state(obj)
    harness.expect_error(lambda: harness.bind(obj), "Armature modifier")
    assert stack_state(obj) == before and not obj.skinkit.bound


def test_bind_refuses_an_empty_mesh():
    mesh = bpy.data.meshes.new("Empty")
    obj = bpy.data.objects.new("Empty", mesh)
    bpy.context.scene.collection.objects.link(obj)
    arm = bpy.data.objects.new("Arm", bpy.data.armatures.new("Arm"))
    bpy.context.scene.collection.objects.link(arm)
    obj.modifiers.new("Armature", 'ARMATURE').object = arm
    harness.expect_error(lambda: harness.bind(obj), "no vertices")
    assert not obj.skinkit.bound


def test_bind_refuses_a_dynamic_modifier_before_the_armature_modifier():
    obj, _ = open_tube()
    obj.modifiers.new("Shrinkwrap", 'SHRINKWRAP')
    compat.move_modifier(obj, "Shrinkwrap", 0)
    before = stack_state(obj)
    harness.expect_error(lambda: harness.bind(obj),
                         "Modifier 'Shrinkwrap' (Shrinkwrap) before Armature modifier 'Armature' "
                         "can change from frame to frame")
    assert stack_state(obj) == before and not obj.skinkit.bound


def test_bind_acts_on_every_selected_mesh():
    harness.open_fixture("01_bend_tube")
    first = bpy.data.objects["Tube"]
    second = first.copy()
    second.data = first.data.copy()  # its own mesh: a second part of the character
    second.name = "Tube.second"
    bpy.context.scene.collection.objects.link(second)
    empty = bpy.data.objects.new("NoArmature", bpy.data.meshes.new("NoArmature"))
    bpy.context.scene.collection.objects.link(empty)
    harness.select_only(first)
    second.select_set(True)
    empty.select_set(True)
    # The mesh without an armature is reported, the others bind.
    harness.expect_error(lambda: bpy.ops.skinkit.bind(), "NoArmature")
    assert first.skinkit.bound and second.skinkit.bound and not empty.skinkit.bound
    bpy.context.scene.frame_set(20)
    assert np.abs(harness.evaluated_positions(second) - harness.rest_positions(second)).max() > 0.3
    assert bpy.ops.skinkit.unbind() == {'FINISHED'}
    assert not first.skinkit.bound and not second.skinkit.bound


def test_weights_painted_while_bound_are_picked_up_on_leaving_weight_paint():
    obj, arm = open_tube()
    harness.bind(obj)
    bpy.context.scene.frame_set(24)
    before = harness.evaluated_positions(obj)
    bpy.ops.object.mode_set(mode='WEIGHT_PAINT')
    lower = obj.vertex_groups["Lower"]
    lower.add(list(range(len(obj.data.vertices))), 1.0, 'REPLACE')  # "paint" everything
    bpy.ops.object.mode_set(mode='OBJECT')
    bpy.context.view_layer.update()
    after = harness.evaluated_positions(obj)
    assert np.abs(after - before).max() > 0.1
    np.testing.assert_allclose(after, harness.armature_modifier_now(obj), atol=1e-5)


def test_bind_takes_the_enabled_armature_modifier_and_refuses_two():
    obj, arm = open_tube()
    spare = obj.modifiers.new("Spare", 'ARMATURE')
    spare.object = arm
    spare.show_viewport = spare.show_render = False
    compat.move_modifier(obj, "Spare", 0)  # a switched-off one first
    truth = harness.armature_modifier_truth(obj, False, [20])[20]
    assert harness.bind(obj) == {'FINISHED'}
    assert obj.skinkit.armature_modifier == "Armature"
    bpy.context.scene.frame_set(20)
    np.testing.assert_allclose(harness.evaluated_positions(obj), truth, atol=1e-5)
    assert bpy.ops.skinkit.unbind() == {'FINISHED'}
    spare.show_viewport = True
    harness.expect_error(lambda: harness.bind(obj), "more than one Armature modifier")
    assert not obj.skinkit.bound


def test_failed_rebind_keeps_the_binding():
    obj, _ = open_tube()
    harness.bind(obj)
    before = stack_state(obj)
    for group in list(obj.vertex_groups):
        obj.vertex_groups.remove(group)  # nothing left to bind to
    harness.expect_error(lambda: bpy.ops.skinkit.rebind(), "No vertex group")
    assert obj.skinkit.bound and stack_state(obj) == before


def test_linked_library_objects_are_refused():
    harness.open_fixture("01_bend_tube")
    harness.link_into_new_file(["Tube", "Armature"])
    obj = bpy.data.objects["Tube"]
    assert obj.library is not None
    harness.expect_error(lambda: harness.bind(obj), "linked from a library")


def test_sculpted_rest_shape_is_picked_up_on_leaving_sculpt_mode():
    obj, _ = open_tube()
    harness.bind(obj)
    bpy.context.scene.frame_set(24)
    before = harness.evaluated_positions(obj)
    bpy.ops.object.mode_set(mode='SCULPT')
    bpy.context.view_layer.update()
    co = harness.rest_positions(obj).astype(np.float32)
    co[:, 1] *= 1.5  # what strokes do: move the mesh's own vertices
    obj.data.vertices.foreach_set("co", co.reshape(-1))
    obj.data.update()
    bpy.ops.object.mode_set(mode='OBJECT')
    bpy.context.view_layer.update()
    after = harness.evaluated_positions(obj)
    assert np.abs(after - before).max() > 0.05
    np.testing.assert_allclose(after, harness.armature_modifier_now(obj), atol=1e-5)


def test_packaged_zip_has_the_addon_and_library_under_skinkit():
    import zipfile
    build = os.environ.get("BLENDER_USER_SCRIPTS")
    with zipfile.ZipFile(os.path.join(build, "skinkit.zip")) as z:
        names = z.namelist()
    assert all(n.startswith("skinkit/") for n in names), names[:5]
    for needed in ("skinkit/__init__.py", "skinkit/blender_manifest.toml",
                   "skinkit/native/libskinkit.so", "skinkit/core/__init__.py"):
        assert needed in names, needed
    assert not any("__pycache__" in n for n in names)


harness.run(globals())
