# SPDX-License-Identifier: GPL-3.0-or-later
"""SkinKit's LBS and DQS against Blender's own Armature modifier, on every
fixture and every frame, object transforms of mesh and armature included.
LBS within 1e-5 and DQS within 1e-4 of the mesh's bounding-box diagonal."""

import os
import sys

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import harness  # noqa: E402

FIXTURES = ["01_bend_tube", "02_twist_forearm", "03_humanoid", "04_messy_rig", "05_real_character"]
TOLERANCE = {"LBS": 1e-5, "DQS": 1e-4}


def check_fixture(name):
    harness.open_fixture(name)
    objects = harness.mesh_objects_with_armature()
    assert objects, "fixture %s has no mesh with an Armature modifier" % name
    frame_list = list(harness.frames(bpy.context.scene))
    for obj in objects:
        rest = harness.rest_positions(obj)
        worst = harness.max_errors(obj, frame_list)
        for method in ("LBS", "DQS"):
            print("%s/%s %s: max error %.3g of the bbox diagonal over %d frames"
                  % (name, obj.name, method, worst[method], len(frame_list)))
            assert worst[method] <= TOLERANCE[method], (name, obj.name, method, worst[method])
        moved = 0.0  # the bound mesh (equal to Blender's, as just checked) must move
        for f in frame_list[::4]:
            bpy.context.scene.frame_set(f)
            moved = max(moved, np.linalg.norm(harness.evaluated_positions(obj) - rest, axis=1).max())
        assert moved > 0.05 * harness.bbox_diagonal(rest), \
            "the fixture's animation should deform the mesh"


def test_bend_tube():
    check_fixture("01_bend_tube")


def test_twist_forearm():
    check_fixture("02_twist_forearm")


def test_humanoid():
    check_fixture("03_humanoid")


def test_messy_rig():
    check_fixture("04_messy_rig")


def test_real_character():
    # Khronos' RiggedFigure (CC BY 4.0, Cesium), imported from glTF with its
    # artist-painted weights and its own animation.
    check_fixture("05_real_character")


harness.run(globals())
