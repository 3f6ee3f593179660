# SPDX-License-Identifier: GPL-3.0-or-later
"""The bake equals Blender's own Armature modifier at every frame on rigs
that the fast path (poses straight from the action, skinkit.core.pose) must
either reproduce or hand to Blender's evaluation: Rest Position, location
keys on a connected bone, Time Remapping, NLA, drivers, constraints, every
rotation mode, hinge bones, bones without Local Location, Inherit Scale
modes, an armature under an animated parent, a mesh that moves relative to
its armature. Each case says which path it expects and checks both the
path taken and the positions, per frame, to 1e-5 of the mesh's size."""

import math
import os
import sys
import tempfile

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import harness  # noqa: E402

from skinkit.blender.deformer import live  # noqa: E402
from skinkit.blender.features.bake import bake  # noqa: E402
from skinkit.core import point_cache  # noqa: E402

TOLERANCE = 1e-5  # of the bounding-box diagonal


def tube():
    harness.open_fixture("01_bend_tube")
    scene = bpy.context.scene
    return bpy.data.objects["Tube"], bpy.data.objects["Armature"], scene


def key(pb, path, frames_values):
    for f, v in frames_values:
        setattr(pb, path, v)
        pb.keyframe_insert(path, frame=f)


def disconnect(arm, name):
    """Clears Connected on a bone (an edit-bone flag)."""
    harness.select_only(arm)
    bpy.ops.object.mode_set(mode='EDIT')
    arm.data.edit_bones[name].use_connect = False
    bpy.ops.object.mode_set(mode='OBJECT')
    assert not arm.data.bones[name].use_connect


def baked(obj, frames, direct=True):
    folder = tempfile.mkdtemp()
    job = bake.BakeJob([obj], frames, "PC2", lambda o: os.path.join(folder, "x.pc2"), "LBS")
    job.run(direct=direct)
    took_direct = job.direct
    path = job.finish()[obj.name]
    return point_cache.read_pc2(path)[0], took_direct


def check(obj, frames, direct_expected, what):
    """Bakes obj (unbound: from its Armature modifier) both ways and compares
    each frame with the Armature modifier."""
    src = bake.bake_source(obj)
    reason = bake.direct_reason(src)
    bake.release(src)
    assert (reason is None) == direct_expected, (what, reason)
    truth = harness.armature_modifier_truth(obj, False, frames)
    diag = harness.bbox_diagonal(harness.rest_positions(obj))
    for direct in (True, False):
        data, took_direct = baked(obj, frames, direct)
        assert took_direct == (direct and direct_expected), (what, direct)
        for i, f in enumerate(frames):
            err = np.linalg.norm(data[i] - truth[f], axis=1).max() / diag
            assert err < TOLERANCE, "%s (direct=%s) frame %d: %.3g of the size" % (
                what, direct, f, err)
    return truth


def test_rest_position_bakes_the_rest_shape():
    obj, arm, scene = tube()
    arm.data.pose_position = 'REST'
    truth = check(obj, list(range(1, 25)), True, "Rest Position")
    np.testing.assert_allclose(truth[24], harness.rest_positions(obj), atol=1e-5)


def test_location_keys_on_a_connected_bone_are_ignored_as_blender_does():
    obj, arm, scene = tube()
    lower = arm.pose.bones["Lower"]
    assert lower.bone.use_connect
    key(lower, "location", [(1, (0.0, 0.0, 0.0)), (24, (0.4, 0.2, -0.3))])
    check(obj, [1, 6, 12, 24], True, "connected location keys")
    disconnect(arm, "Lower")  # now the keys count
    lower = arm.pose.bones["Lower"]
    check(obj, [1, 6, 12, 24], True, "unconnected location keys")


def test_time_remapping_evaluates_the_stretched_time_and_plays_back():
    obj, arm, scene = tube()
    for old, new in ((100, 50), (50, 100)):
        scene.render.frame_map_old, scene.render.frame_map_new = old, new
        frames = list(range(1, 25))
        truth = check(obj, frames, True, "Time Remapping %d/%d" % (old, new))
        # The playback helper plays the cache on the frames it was baked on.
        folder = tempfile.mkdtemp()
        job = bake.BakeJob([obj], frames, "PC2", lambda o: os.path.join(folder, "p.pc2"), "LBS")
        job.run()
        path = job.finish()[obj.name]
        arm_mod = obj.modifiers["Armature"]
        arm_mod.show_viewport = False
        cache = bake.play_cache(obj, path, "PC2", frames[0])
        diag = harness.bbox_diagonal(harness.rest_positions(obj))
        for f in (1, 5, 11, 24):
            scene.frame_set(f)
            err = np.linalg.norm(harness.evaluated_positions(obj) - truth[f], axis=1).max()
            assert err / diag < TOLERANCE, ("playback", old, new, f, err / diag)
        obj.modifiers.remove(cache)
        arm_mod.show_viewport = True


def test_nla_strips_go_through_blenders_evaluation():
    obj, arm, scene = tube()
    anim = arm.animation_data
    action = anim.action
    track = anim.nla_tracks.new()
    strip = track.strips.new("walk", 1, action)
    strip.scale = 0.5  # plays the action twice as fast
    anim.action = None
    check(obj, list(range(1, 25)), False, "NLA")


def test_drivers_go_through_blenders_evaluation():
    obj, arm, scene = tube()
    lower = arm.pose.bones["Lower"]
    fc = arm.driver_add('pose.bones["Lower"].rotation_quaternion', 1)
    fc.driver.expression = "sin(frame / 5.0)"
    check(obj, list(range(1, 25)), False, "driver")
    assert lower.rotation_mode == 'QUATERNION'


def test_constraints_go_through_blenders_evaluation():
    obj, arm, scene = tube()
    c = arm.pose.bones["Lower"].constraints.new('LIMIT_ROTATION')
    c.use_limit_x, c.min_x, c.max_x = True, 0.0, math.radians(40)
    check(obj, list(range(1, 25)), False, "bone constraint")


def test_every_rotation_mode_hinge_and_local_location_match_blender():
    obj, arm, scene = tube()
    upper, lower = arm.pose.bones["Upper"], arm.pose.bones["Lower"]
    arm.animation_data_clear()
    upper.rotation_mode = 'AXIS_ANGLE'
    key(upper, "rotation_axis_angle", [(1, (0.0, 1.0, 0.0, 0.0)), (24, (0.6, 1.0, 0.3, 0.2))])
    key(upper, "scale", [(1, (1.0, 1.0, 1.0)), (24, (1.3, 0.8, 1.1))])
    key(upper, "location", [(1, (0.0, 0.0, 0.0)), (24, (0.1, -0.2, 0.05))])
    disconnect(arm, "Lower")
    upper, lower = arm.pose.bones["Upper"], arm.pose.bones["Lower"]
    key(lower, "location", [(1, (0.0, 0.0, 0.0)), (24, (0.2, 0.1, 0.0))])
    for order in ('XYZ', 'ZXY', 'YZX'):
        lower.rotation_mode = order
        key(lower, "rotation_euler", [(1, (0.0, 0.0, 0.0)), (24, (1.1, -0.4, 0.7))])
        for inherit_rotation, inherit_scale, local in ((True, 'FULL', True),
                                                       (False, 'FULL', True),
                                                       (True, 'FULL', False),
                                                       (False, 'AVERAGE', False),
                                                       (False, 'NONE', True),
                                                       (False, 'NONE_LEGACY', True)):
            b = lower.bone
            b.use_inherit_rotation, b.inherit_scale, b.use_local_location = \
                inherit_rotation, inherit_scale, local
            check(obj, [1, 9, 24], True, "%s inherit rotation %s scale %s local location %s"
                  % (order, inherit_rotation, inherit_scale, local))
    lower.bone.use_inherit_rotation, lower.bone.inherit_scale = True, 'ALIGNED'
    check(obj, [1, 9, 24], False, "Inherit Scale Aligned")


def test_an_armature_under_an_animated_parent_and_a_mesh_that_moves_relative_to_it():
    obj, arm, scene = tube()
    root = bpy.data.objects.new("Root", None)
    scene.collection.objects.link(root)
    arm.parent = root
    key(root, "location", [(1, (0.0, 0.0, 0.0)), (24, (2.0, 1.0, 0.5))])
    key(root, "rotation_euler", [(1, (0.0, 0.0, 0.0)), (24, (0.5, 0.0, 1.0))])
    key(arm, "location", [(1, (0.0, 0.0, 0.0)), (24, (0.0, 1.0, 0.0))])
    assert obj.parent == arm
    check(obj, [1, 8, 16, 24], True, "armature under an animated parent, mesh its child")
    world = obj.matrix_world.copy()
    obj.parent = None
    obj.matrix_world = world
    check(obj, [1, 8, 16, 24], False, "mesh not parented to a moving armature")
    key(obj, "location", [(1, tuple(obj.location)), (24, (1.0, 2.0, 3.0))])
    arm.parent = None
    for f in (1, 24):
        arm.keyframe_delete("location", frame=f)  # the armature stands still now
    assert not [fc for fc in harness.fcurves(arm) if fc.data_path == "location"]
    check(obj, [1, 8, 16, 24], False, "animated mesh object")


def test_the_fast_path_reads_the_action_blender_evaluates():
    """An F-curve modifier added by a script without an update tag is not in
    the copy Blender evaluates: the bake must follow Blender, not the edit."""
    obj, arm, scene = tube()
    for fc in harness.fcurves(arm):
        fc.modifiers.new('CYCLES')
    check(obj, [1, 12, 30, 41], True, "untagged F-curve modifiers")
    arm.animation_data.action.update_tag()
    truth = check(obj, [1, 12, 30, 41], True, "tagged F-curve modifiers")
    np.testing.assert_allclose(truth[41], harness.armature_modifier_truth(obj, False, [18])[18],
                               atol=1e-5)  # 41 cycles back onto 18 (keys at 1 and 24)


def test_a_bound_mesh_bakes_with_the_live_deformers_own_skin():
    obj, arm, scene = tube()
    harness.bind(obj)
    skin = live.live_skin(obj)
    src = bake.bake_source(obj)
    assert src is skin
    frames = list(range(1, 25))
    live_positions = {}
    for f in frames:
        scene.frame_set(f)
        live_positions[f] = harness.evaluated_positions(obj)
    data, took_direct = baked(obj, frames)
    assert took_direct
    for i, f in enumerate(frames):
        np.testing.assert_allclose(data[i], live_positions[f], atol=1e-5, err_msg=str(f))
    # The bake handed the skin back untouched: the live deformer still deforms with it.
    assert live.live_skin(obj) is skin and skin.skin is not None
    scene.frame_set(7)
    np.testing.assert_allclose(harness.evaluated_positions(obj), live_positions[7], atol=1e-5)
    np.testing.assert_allclose(harness.evaluated_positions(obj), harness.armature_modifier_now(obj),
                               atol=1e-5)


harness.run(globals())
