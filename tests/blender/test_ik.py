# SPDX-License-Identifier: GPL-3.0-or-later
"""IK chains in Blender: solved live before skinning (the bound mesh follows
the solved pose exactly as the Armature modifier would), exact where
Blender's IK constraint leaves a residual, bending to the same side for the
same pole, keyed targets respected, baked to sparse FK keys within the
error bound, clear messages for broken chains, saved with the file."""

import math
import os
import sys

import bpy
import numpy as np
from mathutils import Vector

sys.path.insert(0, os.path.dirname(__file__))
import harness  # noqa: E402

from skinkit.blender.features.ik import chains as ik  # noqa: E402


def leg():
    """The bend tube, bound, with a target and a pole and one chain."""
    harness.open_fixture("01_bend_tube")
    obj = bpy.data.objects["Tube"]
    arm = bpy.data.objects["Armature"]
    harness.bind(obj)
    target = bpy.data.objects.new("Target", None)
    pole = bpy.data.objects.new("Pole", None)
    for o in (target, pole):
        bpy.context.scene.collection.objects.link(o)
    pole.location = arm.matrix_world @ Vector((0.0, -3.0, 1.0))  # the knee bends towards -Y
    chain = arm.skinkit.ik_chains.add()
    chain.name = "Leg"
    chain.upper, chain.lower = "Upper", "Lower"
    chain.target, chain.pole = target, pole
    return obj, arm, target, pole, chain


def joints(arm):
    pb = arm.pose.bones
    w = arm.matrix_world
    return (np.array(w @ pb["Upper"].head), np.array(w @ pb["Lower"].head),
            np.array(w @ pb["Lower"].tail))


def place(target, point):
    target.location = point
    bpy.context.view_layer.update()


def random_targets(count, seed=1, reach=(0.3, 1.95)):
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(count, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    r = rng.uniform(*reach, size=count)  # the chain is 2 long
    return d * r[:, None]


def test_live_chain_reaches_keeps_lengths_and_bends_to_the_pole_and_the_skin_follows():
    obj, arm, target, pole, chain = leg()
    scene = bpy.context.scene
    scene.frame_set(12)  # an animated FK pose underneath
    for t in random_targets(40):
        place(target, Vector(t))
        root, mid, end = joints(arm)
        assert np.linalg.norm(end - t) < 1e-5 * 2.0, (t, end)
        assert abs(np.linalg.norm(mid - root) - 1.0) < 1e-5
        assert abs(np.linalg.norm(end - mid) - 1.0) < 1e-5
        axis = (t - root) / np.linalg.norm(t - root)
        p = np.array(pole.location) - root
        p_perp = p - axis * p.dot(axis)
        m_perp = (mid - root) - axis * (mid - root).dot(axis)
        assert m_perp.dot(p_perp) > 0 or np.linalg.norm(m_perp) < 1e-6  # the pole's side
        normal = np.cross(axis, p_perp)
        assert abs((mid - root).dot(normal / np.linalg.norm(normal))) < 1e-5  # in the plane
    # SkinKit deforms the mesh by the solved pose as Blender's modifier would.
    diag = harness.bbox_diagonal(harness.rest_positions(obj))
    err = np.linalg.norm(harness.evaluated_positions(obj) - harness.armature_modifier_now(obj),
                         axis=1).max() / diag
    assert err < 1e-5, err
    # Out of reach: straight towards the target; with stretch it reaches.
    place(target, Vector((0.0, 3.0, 0.5)))
    root, mid, end = joints(arm)
    direction = np.array([0.0, 3.0, 0.5]) - root
    direction /= np.linalg.norm(direction)
    assert np.linalg.norm(np.cross(end - root, direction)) < 1e-5
    assert ik.status[("Armature", "Leg")] == "target out of reach", ik.status
    chain.max_stretch = 2.0
    bpy.context.view_layer.update()
    root, mid, end = joints(arm)
    assert np.linalg.norm(end - [0.0, 3.0, 0.5]) < 1e-4
    assert ik.status[("Armature", "Leg")] == "", ik.status


def test_keyed_target_is_followed_on_every_frame():
    obj, arm, target, pole, chain = leg()
    for f, point in ((1, (0.5, 0.0, 1.2)), (24, (-0.4, 0.6, 0.9))):
        target.location = point
        target.keyframe_insert("location", frame=f)
    scene = bpy.context.scene
    for f in (1, 7, 13, 24):
        scene.frame_set(f)
        _, _, end = joints(arm)
        assert np.linalg.norm(end - np.array(target.matrix_world.translation)) < 1e-5, f


def blender_constraint_rig(arm, target, pole, pole_angle):
    """A copy of the armature with Blender's own IK constraint (chain 2)."""
    other = arm.copy()
    other.data = arm.data.copy()
    other.animation_data_clear()
    other.skinkit.ik_chains.clear()
    bpy.context.scene.collection.objects.link(other)
    c = other.pose.bones["Lower"].constraints.new('IK')
    c.target, c.pole_target, c.pole_angle, c.chain_count = target, pole, pole_angle, 2
    return other


def test_exact_where_blenders_ik_constraint_leaves_a_residual_same_bend_side():
    obj, arm, target, pole, chain = leg()
    arm.animation_data_clear()
    for pb in arm.pose.bones:
        pb.matrix_basis.identity()
    ik.forget_fk(arm)
    # Find the pole angle for which Blender's constraint bends towards the pole.
    # Anywhere in reach, and near full extension where iterative IK converges slowest.
    targets = np.concatenate([random_targets(200, seed=3),
                              random_targets(50, seed=4, reach=(1.95, 1.999))])
    best = None
    for angle in (0.0, math.pi / 2, -math.pi / 2, math.pi):
        rig = blender_constraint_rig(arm, target, pole, angle)
        place(target, Vector((0.3, 0.2, 1.4)))
        root, mid, _ = joints(rig)
        side = (mid - root).dot(np.array(pole.location) - root)
        bpy.data.objects.remove(rig)
        if best is None or side > best[1]:
            best = (angle, side)
    rig = blender_constraint_rig(arm, target, pole, best[0])
    ours, theirs, same_side = [], [], 0
    for t in targets:
        place(target, Vector(t))
        r1, m1, e1 = joints(arm)
        r2, m2, e2 = joints(rig)
        ours.append(np.linalg.norm(e1 - t))
        theirs.append(np.linalg.norm(e2 - t))
        axis = (t - r1) / np.linalg.norm(t - r1)
        a = (m1 - r1) - axis * (m1 - r1).dot(axis)
        b = (m2 - r2) - axis * (m2 - r2).dot(axis)
        same_side += a.dot(b) >= 0
    ours, theirs = np.array(ours), np.array(theirs)
    print("end-effector residual over %d reachable targets (chain length 2): SkinKit max %.2e "
          "mean %.2e; Blender IK constraint max %.2e mean %.2e; same bend side %d/%d"
          % (len(targets), ours.max(), ours.mean(), theirs.max(), theirs.mean(), same_side,
             len(targets)))
    assert ours.max() < 1e-5 * 2.0
    assert theirs.max() > ours.max()
    near = slice(200, None)
    print("near full extension: SkinKit max %.2e, Blender max %.2e"
          % (ours[near].max(), theirs[near].max()))
    # Exact there too, where the iterative constraint converges slowest.
    assert ours[near].max() < 1e-5 * 2.0 and theirs[near].max() > ours[near].max()
    assert same_side >= 0.97 * len(targets)


def test_bake_to_sparse_keys_within_the_error_bound():
    obj, arm, target, pole, chain = leg()
    arm.animation_data_clear()  # IK over a still FK pose, the target moving steadily
    for pb in arm.pose.bones:
        pb.matrix_basis.identity()
    ik.forget_fk(arm)
    scene = bpy.context.scene
    for f, point in ((1, (0.5, 0.0, 1.2)), (12, (0.2, -0.3, 1.6)), (24, (-0.4, 0.6, 0.9))):
        target.location = point
        target.keyframe_insert("location", frame=f)
    for fc in harness.fcurves(target):
        for kp in fc.keyframe_points:
            kp.interpolation = 'LINEAR'
    solved = {}
    for f in range(1, 25):
        scene.frame_set(f)
        solved[f] = np.array(joints(arm))
    harness.select_only(arm)
    tolerance = 0.01  # 0.5% of the chain length
    assert bpy.ops.skinkit.bake_ik(tolerance=tolerance) == {'FINISHED'}
    assert not chain.enabled
    keys = {len(fc.keyframe_points) for fc in harness.fcurves(arm)
            if 'Lower"].rotation_quaternion' in fc.data_path}
    assert keys and max(keys) <= 12, keys  # sparse: at most half the frames
    for f in range(1, 25):
        scene.frame_set(f)
        got = np.array(joints(arm))
        assert np.linalg.norm(got - solved[f], axis=1).max() <= tolerance * 1.01, f


def test_fk_ik_blend_settles_and_euler_keys_outside_the_bake_are_not_lost():
    obj, arm, target, pole, chain = leg()
    bpy.context.scene.frame_set(12)
    chain.weight = 0.5
    place(target, Vector((0.4, 0.3, 1.3)))
    first = [pb.matrix_basis.copy() for pb in arm.pose.bones]
    for _ in range(4):  # repeated updates without a change: the pose stays
        bpy.context.view_layer.update()
        assert ik.update_armature(arm) == {}
    for pb, m in zip(arm.pose.bones, first):
        assert max(abs(a - b) for ra, rb in zip(pb.matrix_basis, m) for a, b in zip(ra, rb)) < 1e-5
    # A chain bone animated in Euler outside the range: a clear refusal, keys kept.
    upper = arm.pose.bones["Upper"]
    upper.rotation_mode = 'XYZ'
    upper.keyframe_insert("rotation_euler", frame=40)
    keys = sum(len(fc.keyframe_points) for fc in harness.fcurves(arm))
    harness.select_only(arm)
    harness.expect_error(lambda: bpy.ops.skinkit.bake_ik(use_scene_range=True), "outside frames")
    assert sum(len(fc.keyframe_points) for fc in harness.fcurves(arm)) == keys


def test_constraints_on_chain_bones_reach_the_skin_at_the_next_update():
    obj, arm, target, pole, chain = leg()
    c = arm.pose.bones["Lower"].constraints.new('LIMIT_ROTATION')
    c.use_limit_x, c.min_x, c.max_x = True, -0.3, 0.3
    c.owner_space = 'LOCAL'
    place(target, Vector((0.5, 0.3, 1.2)))
    # In the update that solved the chain the skin follows the plain parent
    # rule; in a window a timer then skins Blender's evaluation of the written
    # pose, constraint included. That timer's call:
    from skinkit.blender.deformer import handlers
    bpy.context.evaluated_depsgraph_get()
    handlers._reskin()
    diag = harness.bbox_diagonal(harness.rest_positions(obj))
    err = np.linalg.norm(harness.evaluated_positions(obj) - harness.armature_modifier_now(obj),
                         axis=1).max() / diag
    assert err < 1e-5, err


def test_add_chain_from_the_active_bone_in_object_mode():
    harness.open_fixture("01_bend_tube")
    arm = bpy.data.objects["Armature"]
    harness.select_only(arm)
    assert arm.mode == 'OBJECT'
    arm.data.bones.active = arm.data.bones["Lower"]
    assert bpy.ops.skinkit.ik_chain_add() == {'FINISHED'}
    chain = arm.skinkit.ik_chains[-1]
    assert (chain.name, chain.upper, chain.lower) == ("Lower", "Upper", "Lower")
    assert bpy.ops.skinkit.ik_chain_add() == {'FINISHED'}  # the same bones again
    assert arm.skinkit.ik_chains[-1].name == "Lower.002"
    arm.data.bones.active = arm.data.bones["Upper"]  # the root: no parent to pair with
    harness.expect_error(lambda: bpy.ops.skinkit.ik_chain_add(), "no parent")
    assert len(arm.skinkit.ik_chains) == 2


def test_broken_chain_gives_a_message_and_changes_nothing():
    obj, arm, target, pole, chain = leg()
    chain.lower = "Nope"
    bpy.context.scene.frame_set(5)
    assert ik.status[("Armature", "Leg")] == "IK chain 'Leg': lower bone 'Nope' is missing", \
        ik.status
    harness.select_only(arm)
    harness.expect_error(lambda: bpy.ops.skinkit.bake_ik(), "missing")


def test_chains_are_saved_with_the_file():
    obj, arm, target, pole, chain = leg()
    chain.soften, chain.max_stretch, chain.pole_angle = 0.2, 1.3, 0.5
    path = harness.temp_blend("ik")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    harness.factory_reset()
    bpy.ops.wm.open_mainfile(filepath=path)
    c = bpy.data.objects["Armature"].skinkit.ik_chains["Leg"]
    assert (c.upper, c.lower, c.target.name, c.pole.name) == ("Upper", "Lower", "Target", "Pole")
    assert abs(c.soften - 0.2) < 1e-6 and abs(c.max_stretch - 1.3) < 1e-6


harness.run(globals())
