# SPDX-License-Identifier: GPL-3.0-or-later
"""B-Bones: a vertex weighted to a bone with segments follows the segments as
in Blender's Armature modifier (split between the two joints around it),
with curved, eased bones, for LBS and DQS, also when the mesh moves relative
to the armature (the split is redone)."""

import os
import sys

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import harness  # noqa: E402


def bendy_tube():
    harness.open_fixture("01_bend_tube")
    obj = bpy.data.objects["Tube"]
    arm = bpy.data.objects["Armature"]
    for bone in arm.data.bones:
        bone.bbone_segments = 5
    arm.data.bones["Upper"].bbone_easeout = 2.0
    lower = arm.pose.bones["Lower"]
    lower.bbone_curveinx = 0.3     # a curve in the pose, keyed so the pose changes over time
    lower.keyframe_insert("bbone_curveinx", frame=1)
    lower.bbone_curveinx = -0.4
    lower.keyframe_insert("bbone_curveinx", frame=24)
    return obj, arm


def compare(obj, frames, label):
    worst = harness.max_errors(obj, frames)
    print("%s: max error LBS %.2e, DQS %.2e" % (label, worst["LBS"], worst["DQS"]))
    assert worst["LBS"] < 1e-5 and worst["DQS"] < 1e-4, worst


def test_bbones_match_the_armature_modifier():
    obj, _ = bendy_tube()
    compare(obj, [1, 8, 16, 24], "B-Bones")


def test_bbone_split_follows_a_moving_mesh():
    obj, arm = bendy_tube()
    obj.parent = None
    obj.location = (0.0, 0.0, 0.0)
    obj.keyframe_insert("location", frame=1)
    obj.location = (0.0, 0.2, 0.4)  # slides along the bones: other segments take over
    obj.keyframe_insert("location", frame=24)
    compare(obj, [1, 12, 24], "B-Bones, moving mesh")


def test_a_bbone_is_not_a_plain_bone():
    # Guard against a test that cannot fail: with segments the Armature
    # modifier's result differs from the same rig without them.
    obj, arm = bendy_tube()
    bpy.context.scene.frame_set(16)
    curved = harness.evaluated_positions(obj)
    for bone in arm.data.bones:
        bone.bbone_segments = 1
    bpy.context.scene.frame_set(16)
    assert np.abs(harness.evaluated_positions(obj) - curved).max() > 1e-3


harness.run(globals())
