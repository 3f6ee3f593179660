# SPDX-License-Identifier: GPL-3.0-or-later
"""Pose-space correctives: exact at their pose for every skinning method,
no effect at rest, continuous in between, independent drivers coexist,
the sculpt/apply/edit/mirror workflow, saved with the file."""

import os
import sys

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import harness  # noqa: E402

from skinkit.blender.data import correctives  # noqa: E402


def sculpted_target(obj, bulge=0.05):
    """A mesh object with obj's current deformed shape pushed out by a bump
    around the elbow: the 'sculpt'."""
    posed = harness.evaluated_positions(obj)
    rest = harness.rest_positions(obj)
    bump = np.exp(-((rest[:, 2] - 1.0) / 0.2) ** 2)[:, None]
    radial = posed - posed.mean(0)
    radial /= np.maximum(np.linalg.norm(radial, axis=1, keepdims=True), 1e-9)
    goal = posed + bulge * bump * radial
    mesh = bpy.data.meshes.new("Sculpt")
    mesh.vertices.add(len(goal))
    target = bpy.data.objects.new("Sculpt", mesh)
    bpy.context.scene.collection.objects.link(target)
    target.matrix_world = obj.matrix_world.copy()
    mesh.vertices.foreach_set("co", goal.astype(np.float32).reshape(-1))
    return target, goal


def test_exact_at_its_pose_for_every_method_and_nothing_at_rest():
    for method in ("LBS", "DQS", "BLEND", "COR"):
        harness.open_fixture("01_bend_tube")
        obj = bpy.data.objects["Tube"]
        harness.bind(obj)
        obj.skinkit.method = method
        scene = bpy.context.scene
        scene.frame_set(1)
        at_rest = harness.evaluated_positions(obj)
        scene.frame_set(24)
        target, goal = sculpted_target(obj)
        harness.select_only(obj)
        assert bpy.ops.skinkit.add_corrective(target_object=target.name, name="Elbow") == {'FINISHED'}
        diag = harness.bbox_diagonal(harness.rest_positions(obj))
        err = np.linalg.norm(harness.evaluated_positions(obj) - goal, axis=1).max() / diag
        assert err < 1e-5, (method, err)
        c = obj.skinkit.correctives["Elbow"]
        assert sorted(d.name for d in c.drivers) == ["Lower", "Upper"]
        scene.frame_set(1)
        np.testing.assert_allclose(harness.evaluated_positions(obj), at_rest, atol=1e-6 * diag)
        # Continuous in between: no jumps from frame to frame.
        previous, jumps = None, []
        for f in range(1, 25):
            scene.frame_set(f)
            p = harness.evaluated_positions(obj)
            if previous is not None:
                jumps.append(np.linalg.norm(p - previous, axis=1).max())
            previous = p
        assert max(jumps) < 4 * np.median(jumps) + 1e-6, (method, max(jumps), np.median(jumps))


def pose(arm, name, angle, axis=(1.0, 0.0, 0.0)):
    from mathutils import Quaternion
    pb = arm.pose.bones[name]
    pb.rotation_mode = 'QUATERNION'
    pb.rotation_quaternion = Quaternion(axis, angle)
    bpy.context.view_layer.update()


def test_two_correctives_with_different_drivers_each_exact_at_its_pose():
    harness.open_fixture("03_humanoid")
    obj = bpy.data.objects["Body"]
    arm = bpy.data.objects["Armature"]
    arm.animation_data_clear()
    for pb in arm.pose.bones:
        pb.matrix_basis.identity()
    harness.bind(obj)
    diag = harness.bbox_diagonal(harness.rest_positions(obj))
    goals = {}
    for name, bone, angle in (("Knee", "Shin.L", 1.0), ("Elbow", "Forearm.R", -1.1)):
        for pb in arm.pose.bones:
            pb.matrix_basis.identity()
        pose(arm, bone, angle)
        target, goal = sculpted_target(obj, bulge=0.01)
        harness.select_only(obj)
        assert bpy.ops.skinkit.add_corrective(target_object=target.name, name=name) == {'FINISHED'}
        goals[name] = (bone, angle, goal)
    for name, (bone, angle, goal) in goals.items():
        for pb in arm.pose.bones:
            pb.matrix_basis.identity()
        pose(arm, bone, angle)
        err = np.linalg.norm(harness.evaluated_positions(obj) - goal, axis=1).max() / diag
        assert err < 1e-5, (name, err)


def test_exact_with_scaled_bones_in_both_dqs_scale_rules():
    for rule in ('TWO_PHASE', 'PIVOT'):
        harness.open_fixture("01_bend_tube")
        obj = bpy.data.objects["Tube"]
        arm = bpy.data.objects["Armature"]
        harness.bind(obj)
        obj.skinkit.method = 'DQS'
        obj.skinkit.dqs_scale = rule
        bpy.context.scene.frame_set(20)
        arm.pose.bones["Lower"].scale = (1.3, 0.8, 1.2)
        bpy.context.view_layer.update()
        target, goal = sculpted_target(obj)
        harness.select_only(obj)
        assert bpy.ops.skinkit.add_corrective(target_object=target.name, name="Scaled") == \
            {'FINISHED'}
        diag = harness.bbox_diagonal(harness.rest_positions(obj))
        err = np.linalg.norm(harness.evaluated_positions(obj) - goal, axis=1).max() / diag
        assert err < 1e-5, (rule, err)


def test_sculpt_apply_edit_mirror_and_save():
    harness.open_fixture("01_bend_tube")
    obj = bpy.data.objects["Tube"]
    harness.bind(obj)
    bpy.context.scene.frame_set(20)
    harness.select_only(obj)
    assert bpy.ops.skinkit.corrective_sculpt() == {'FINISHED'}
    copy = obj.skinkit.corrective_sculpt
    assert copy is not None and bpy.context.view_layer.objects.active == copy
    copy_name = copy.name
    co = np.empty(len(copy.data.vertices) * 3, dtype=np.float32)
    copy.data.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3)
    co[:, 0] += 0.02  # "sculpt": move everything a little
    copy.data.vertices.foreach_set("co", co.reshape(-1))
    assert bpy.ops.skinkit.corrective_apply() == {'FINISHED'}
    assert obj.skinkit.corrective_sculpt is None and copy_name not in bpy.data.objects
    diag = harness.bbox_diagonal(harness.rest_positions(obj))
    assert np.linalg.norm(harness.evaluated_positions(obj) - co, axis=1).max() / diag < 1e-5
    # Edit: from another pose, Edit goes back to the sample pose and makes a
    # copy; sculpting it again and applying replaces the same corrective.
    arm = obj.skinkit.armature
    arm.animation_data_clear()
    for pb in arm.pose.bones:
        pb.matrix_basis.identity()
    bpy.context.view_layer.update()
    harness.select_only(obj)
    obj.skinkit.corrective_active = 0
    assert bpy.ops.skinkit.corrective_edit() == {'FINISHED'}
    copy = obj.skinkit.corrective_sculpt
    co2 = np.empty(len(copy.data.vertices) * 3, dtype=np.float32)
    copy.data.vertices.foreach_get("co", co2)
    co2 = co2.reshape(-1, 3)
    np.testing.assert_allclose(co2, co, atol=1e-4 * diag)  # the corrected shape at its pose
    co2[:, 1] += 0.01
    copy.data.vertices.foreach_set("co", co2.reshape(-1))
    assert bpy.ops.skinkit.corrective_apply() == {'FINISHED'}
    assert len(obj.skinkit.correctives) == 1
    assert np.linalg.norm(harness.evaluated_positions(obj) - co2, axis=1).max() / diag < 1e-5
    # Mirror: a second corrective appears with its own shape key.
    assert bpy.ops.skinkit.corrective_mirror() == {'FINISHED'}
    assert len(obj.skinkit.correctives) == 2
    assert correctives.key_name(obj.skinkit.correctives[1].name) in obj.data.shape_keys.key_blocks
    # Saved and reopened: the same result at the pose.
    before = harness.evaluated_positions(obj)
    path = harness.temp_blend("correctives")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    harness.factory_reset()
    bpy.ops.wm.open_mainfile(filepath=path)
    obj = bpy.data.objects["Tube"]
    bpy.context.scene.frame_set(19)
    bpy.context.scene.frame_set(20)  # no animation now: the pose stays
    np.testing.assert_allclose(harness.evaluated_positions(obj), before, atol=1e-5)
    # Remove both: back to plain skinning.
    harness.select_only(obj)
    assert bpy.ops.skinkit.corrective_remove() == {'FINISHED'}
    obj.skinkit.corrective_active = 0
    assert bpy.ops.skinkit.corrective_remove() == {'FINISHED'}
    assert len(obj.skinkit.correctives) == 0


def test_sculpt_copy_leads_on_unsculpted_apply_refused_cancel_and_back():
    harness.open_fixture("01_bend_tube")
    obj = bpy.data.objects["Tube"]
    harness.bind(obj)
    bpy.context.scene.frame_set(20)
    harness.select_only(obj)
    assert bpy.ops.skinkit.corrective_sculpt() == {'FINISHED'}
    copy = obj.skinkit.corrective_sculpt
    # Nothing sculpted: refused, with a message; no empty corrective.
    harness.expect_error(lambda: bpy.ops.skinkit.corrective_apply(), "Nothing is sculpted")
    assert len(obj.skinkit.correctives) == 0 and obj.skinkit.corrective_sculpt == copy
    # Back to Rig: the mesh is selected, the copy kept; Sculpt goes back to it.
    assert bpy.ops.skinkit.corrective_back() == {'FINISHED'}
    assert bpy.context.view_layer.objects.active == obj and obj.select_get()
    assert obj.skinkit.corrective_sculpt == copy
    assert bpy.ops.skinkit.corrective_resume() == {'FINISHED'}
    assert bpy.context.view_layer.objects.active == copy
    # Cancel: the copy is gone, the mesh selected, no corrective.
    name = copy.name
    assert bpy.ops.skinkit.corrective_cancel() == {'FINISHED'}
    assert name not in bpy.data.objects and obj.skinkit.corrective_sculpt is None
    assert bpy.context.view_layer.objects.active == obj and obj.select_get()
    assert len(obj.skinkit.correctives) == 0


def test_errors_are_clear():
    harness.open_fixture("01_bend_tube")
    obj = bpy.data.objects["Tube"]
    harness.bind(obj)
    bpy.context.scene.frame_set(1)  # at rest
    target, _ = sculpted_target(obj)
    harness.select_only(obj)
    harness.expect_error(lambda: bpy.ops.skinkit.add_corrective(target_object=target.name),
                         "at rest")
    bpy.context.scene.frame_set(20)
    other = bpy.data.objects.new("Tiny", bpy.data.meshes.new("Tiny"))
    bpy.context.scene.collection.objects.link(other)
    harness.expect_error(lambda: bpy.ops.skinkit.add_corrective(target_object="Tiny"), "vertices")



def test_compared_with_the_bundled_corrective_shape_keys_addon():
    import addon_utils
    import time
    name = "animation_add_corrective_shape_key"
    if name not in {m.__name__ for m in addon_utils.modules()}:  # enable() would print a traceback
        harness.skip("the Corrective Shape Keys add-on is not bundled with Blender %s"
                     % bpy.app.version_string)
    assert addon_utils.enable(name, default_set=True) is not None
    rows = []
    for method in ("LBS", "DQS"):
        # Theirs: a shape key on the mesh through its Armature modifier.
        harness.open_fixture("01_bend_tube")
        obj = bpy.data.objects["Tube"]
        obj.modifiers["Armature"].use_deform_preserve_volume = method == "DQS"
        bpy.context.scene.frame_set(24)
        target, goal = sculpted_target(obj)
        diag = harness.bbox_diagonal(harness.rest_positions(obj))
        for o in bpy.context.view_layer.objects:
            o.select_set(o in (obj, target))
        bpy.context.view_layer.objects.active = obj
        start = time.perf_counter()
        bpy.ops.object.add_corrective_pose_shape()
        theirs_time = time.perf_counter() - start
        theirs = np.linalg.norm(harness.evaluated_positions(obj) - goal, axis=1).max() / diag
        # Ours, from the same file.
        harness.open_fixture("01_bend_tube")
        obj = bpy.data.objects["Tube"]
        harness.bind(obj)
        obj.skinkit.method = method
        bpy.context.scene.frame_set(24)
        target, goal = sculpted_target(obj)
        harness.select_only(obj)
        start = time.perf_counter()
        bpy.ops.skinkit.add_corrective(target_object=target.name, name="Elbow")
        ours_time = time.perf_counter() - start
        ours = np.linalg.norm(harness.evaluated_positions(obj) - goal, axis=1).max() / diag
        rows.append((method, theirs, theirs_time, ours, ours_time))
        print("corrective %s: Corrective Shape Keys add-on error %.2e of the diagonal in %.2f s; "
              "SkinKit %.2e in %.3f s" % (method, theirs, theirs_time, ours, ours_time))
        # Both may reach float precision (the add-on iterates through the real
        # modifier, Preserve Volume included): ours must be there in one step.
        assert ours < 1e-6 and ours <= max(theirs, 1e-6), rows[-1]


harness.run(globals())
