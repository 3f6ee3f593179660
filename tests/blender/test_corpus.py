# SPDX-License-Identifier: GPL-3.0-or-later
"""Real rigged characters made by others (open-licensed glTF samples in
blend_fixtures/sources, each with its licence beside it), imported as an
artist would and bound as they come, then in the stacks artists build on
them: every skinned mesh binds (or gets a clear reason) and equals Blender's
own evaluation of its stack under random poses, LBS and DQS."""

import glob
import os
import sys
import warnings

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import harness  # noqa: E402

from skinkit.blender.deformer import live  # noqa: E402

SOURCES = sorted(glob.glob(os.path.join(harness.FIXTURES, "sources", "*.gl[tb]*")))
TOL = 1e-5  # of the bounding-box diagonal: the suite's own (float32 positions)


def import_character(path):
    harness.factory_reset()
    with warnings.catch_warnings():  # Blender 3.4's importer uses np.bool and friends
        warnings.simplefilter("ignore")
        for name, value in (("bool", bool), ("int", int), ("float", float), ("object", object),
                            ("str", str)):
            if not hasattr(np, name):
                setattr(np, name, value)
    if not hasattr(bpy.ops.import_scene, "gltf"):
        import addon_utils  # the bundled glTF add-on, off in factory settings on some builds
        addon_utils.enable("io_scene_gltf2", default_set=True)
    assert bpy.ops.import_scene.gltf(filepath=path) == {'FINISHED'}, path
    skinned = harness.mesh_objects_with_armature()
    assert skinned, "%s has no skinned mesh" % path
    for obj in skinned:
        arm = next(m.object for m in obj.modifiers if m.type == 'ARMATURE')
        if arm.animation_data is not None:
            arm.animation_data_clear()  # the poses below are set by hand
    return skinned


def pose_randomly(armatures, seed, angle=0.5):
    rng = np.random.default_rng(seed)
    for arm in armatures:
        for pb in arm.pose.bones:
            pb.rotation_mode = 'QUATERNION'
            axis = rng.normal(size=3)
            axis /= np.linalg.norm(axis)
            half = 0.5 * angle * rng.uniform(-1, 1)
            pb.rotation_quaternion = (np.cos(half), *(np.sin(half) * axis))
    bpy.context.view_layer.update()


def bind_all(objects):
    harness.select_only(objects[0])
    for obj in objects[1:]:
        obj.select_set(True)
    assert bpy.ops.skinkit.bind() == {'FINISHED'}
    for obj in objects:
        assert obj.skinkit.bound, obj.name
        harness.assert_status(obj, "")


def assert_equals_blender(objects, what):
    armatures = {o.skinkit.armature for o in objects}
    worst = 0.0
    for method in ('LBS', 'DQS'):
        for obj in objects:
            obj.skinkit.method = method
        for seed in (1, 2):
            pose_randomly(armatures, seed)
            for obj in objects:
                harness.assert_status(obj, "")
                got = harness.evaluated_positions(obj)
                want = harness.armature_modifier_now(obj)
                diag = harness.bbox_diagonal(want)
                err = np.linalg.norm(got - want, axis=1).max() / diag
                worst = max(worst, err)
                assert err < TOL, "%s, %s, %s, pose %d: %.3g of the size" % (
                    what, obj.name, method, seed, err)
                if len(want) == len(obj.data.vertices):  # the pose moved it
                    assert np.abs(want - harness.rest_positions(obj)).max() > 1e-3 * diag
    print("  %s: %d meshes, largest difference %.2g of the size" % (what, len(objects), worst))


def test_the_corpus_is_there():
    names = {os.path.basename(p) for p in SOURCES}
    assert {"RiggedFigure.gltf", "CesiumMan.glb", "Fox.glb"} <= names, names
    for path in SOURCES:
        licence = os.path.splitext(path)[0] + ".LICENSE.txt"
        assert os.path.exists(licence), "no licence beside %s" % path


def test_each_character_as_imported():
    for path in SOURCES:
        objects = import_character(path)
        bind_all(objects)
        assert_equals_blender(objects, os.path.basename(path))


def test_each_character_with_a_weld_before_and_a_subdivision_after():
    # The stack an artist builds on a glTF import: its seams welded before the
    # Armature modifier, a subdivision after it.
    for path in SOURCES:
        objects = import_character(path)
        for obj in objects:
            weld = obj.modifiers.new("Weld", 'WELD')
            weld.merge_threshold = 1e-5 * max(obj.dimensions)
            harness.select_only(obj)
            with bpy.context.temp_override(object=obj, active_object=obj):
                bpy.ops.object.modifier_move_to_index(modifier="Weld", index=0)
            obj.modifiers.new("Subdivision", 'SUBSURF').levels = 1
        bind_all(objects)
        assert_equals_blender(objects, os.path.basename(path) + " Weld > Armature > Subdivision")


def test_a_character_instanced_three_times_deforms_per_object():
    path = next(p for p in SOURCES if p.endswith("CesiumMan.glb"))
    objects = import_character(path)
    copies = []
    for i in (1, 2):
        for obj in objects:
            copy = obj.copy()  # shares the mesh
            copy.location.x += 1.5 * i
            obj.users_collection[0].objects.link(copy)
            copies.append(copy)
    everything = objects + copies
    bind_all(everything)
    assert len({o.skinkit.carrier for o in everything}) == len(everything)
    assert_equals_blender(everything, "CesiumMan x3 on one mesh")
    live.clear()


harness.run(globals())
