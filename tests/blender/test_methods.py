# SPDX-License-Identifier: GPL-3.0-or-later
"""The four methods in Blender: switchable live; BLEND at 0 and 1 is
Blender's own LBS and DQS; DQS with scaled bones matches this Blender's
Preserve Volume; COR centers are cached in the mesh and survive save and
reload; the bake path gives the live result for every method."""

import os
import sys

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import harness  # noqa: E402

from skinkit.blender.deformer import mesh_skin as source  # noqa: E402
from skinkit.blender.features.bake import bake  # noqa: E402


def error(a, b, diag):
    return float(np.linalg.norm(a - b, axis=1).max()) / diag


def paint_group(obj, name, weight):
    group = obj.vertex_groups.get(name) or obj.vertex_groups.new(name=name)
    group.add(list(range(len(obj.data.vertices))), weight, 'REPLACE')
    return group


def test_every_method_is_live_and_distinct_when_bent():
    harness.open_fixture("01_bend_tube")
    obj = bpy.data.objects["Tube"]
    rest = harness.rest_positions(obj)
    diag = harness.bbox_diagonal(rest)
    harness.bind(obj)
    scene = bpy.context.scene
    got = {}
    for method in ("LBS", "DQS", "BLEND", "COR"):
        obj.skinkit.method = method
        scene.frame_set(scene.frame_start)
        assert error(harness.evaluated_positions(obj), rest, diag) < 1e-5, method
        scene.frame_set(24)
        got[method] = harness.evaluated_positions(obj)
        assert error(got[method], rest, diag) > 0.05, method
    for a in got:
        for b in got:
            if a < b:
                assert error(got[a], got[b], diag) > 1e-4, (a, b)
    # BLEND without a group is half way, vertex by vertex.
    np.testing.assert_allclose(got["BLEND"], 0.5 * (got["LBS"] + got["DQS"]), atol=1e-5)
    assert obj.skinkit.cor_key and source.CENTERS_ATTRIBUTE in obj.skinkit.carrier.data.attributes
    assert source.CENTERS_ATTRIBUTE not in obj.data.attributes  # the user's mesh is not written


def test_blend_group_at_zero_and_one_is_blenders_lbs_and_dqs():
    harness.open_fixture("03_humanoid")
    obj = bpy.data.objects["Body"]
    frames = [10, 25]
    truth = {m: harness.armature_modifier_truth(obj, m == "DQS", frames) for m in ("LBS", "DQS")}
    diag = harness.bbox_diagonal(harness.rest_positions(obj))
    harness.bind(obj)
    obj.skinkit.method = 'BLEND'
    obj.skinkit.blend_group = "Mix"  # missing: a clear message, rest shape
    bpy.context.scene.frame_set(frames[0])
    harness.assert_status(obj, "Vertex group 'Mix' for the LBS/DQS blend is missing from 'Body'; "
                               "pick another in the SkinKit panel")
    for weight, method in ((0.0, "LBS"), (1.0, "DQS")):
        paint_group(obj, "Mix", weight)
        obj.skinkit.blend_group = ""  # re-read the group: weights were edited
        obj.skinkit.blend_group = "Mix"
        for f in frames:
            bpy.context.scene.frame_set(f)
            err = error(harness.evaluated_positions(obj), truth[method][f], diag)
            assert err < (1e-5 if method == "LBS" else 1e-4), (method, f, err)


def scaled_pose(arm, frame):
    """Frame `frame` of the animation with scale posed on top (the fixture
    keys rotations only)."""
    bpy.context.scene.frame_set(frame)
    arm.pose.bones["Lower"].scale = (1.4, 0.8, 1.25)
    arm.pose.bones["Upper"].scale = (0.9, 1.2, 0.9)
    bpy.context.view_layer.update()


def test_dqs_with_scaled_bones_matches_this_blenders_preserve_volume():
    harness.open_fixture("01_bend_tube")
    obj = bpy.data.objects["Tube"]
    arm = bpy.data.objects["Armature"]
    mod = obj.modifiers["Armature"]
    mod.use_deform_preserve_volume = True
    truth = {}
    for f in (8, 20):
        scaled_pose(arm, f)
        truth[f] = harness.evaluated_positions(obj)
    diag = harness.bbox_diagonal(harness.rest_positions(obj))
    harness.bind(obj)
    obj.skinkit.method = 'DQS'
    assert obj.skinkit.dqs_scale == 'AUTO'
    other = 'TWO_PHASE' if bpy.app.version >= (4, 0, 0) else 'PIVOT'
    for f in (8, 20):
        scaled_pose(arm, f)
        err = error(harness.evaluated_positions(obj), truth[f], diag)
        assert err < 1e-4, (f, err, bpy.app.version_string)
        obj.skinkit.dqs_scale = other  # the other Blender's rule differs here
        assert error(harness.evaluated_positions(obj), truth[f], diag) > 1e-3, f
        obj.skinkit.dqs_scale = 'AUTO'


def test_cor_centers_are_cached_and_survive_save_and_reload():
    harness.open_fixture("02_twist_forearm")
    obj = bpy.data.objects["Forearm"]
    harness.bind(obj)
    obj.skinkit.method = 'COR'
    bpy.context.scene.frame_set(20)
    posed = harness.evaluated_positions(obj)
    key = obj.skinkit.cor_key
    attr = obj.skinkit.carrier.data.attributes[source.CENTERS_ATTRIBUTE]
    centers = np.empty(len(attr.data) * 3, dtype=np.float32)
    attr.data.foreach_get("vector", centers)
    # Centers of a twisting forearm lie near its axis (the Y axis), not on the skin.
    radial = np.linalg.norm(centers.reshape(-1, 3)[:, [0, 2]], axis=1)
    assert np.median(radial) < 0.05, np.median(radial)
    path = harness.temp_blend("cor")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    harness.factory_reset()
    bpy.ops.wm.open_mainfile(filepath=path)
    obj = bpy.data.objects["Forearm"]
    assert obj.skinkit.cor_key == key
    calls = []
    from skinkit.core import skin as core_skin
    original = core_skin.Skin.compute_centers

    def counting(self, *args, **kwargs):
        calls.append(1)
        return original(self, *args, **kwargs)
    core_skin.Skin.compute_centers = counting
    try:
        bpy.context.scene.frame_set(1)
        bpy.context.scene.frame_set(20)
    finally:
        core_skin.Skin.compute_centers = original
    np.testing.assert_allclose(harness.evaluated_positions(obj), posed, atol=1e-6)
    assert calls == [], "centers were recomputed instead of read from the cache"
    harness.select_only(obj)
    assert bpy.ops.skinkit.unbind() == {'FINISHED'}
    assert source.CENTERS_ATTRIBUTE not in obj.data.attributes and not obj.skinkit.cor_key
    assert not any(o.get("skinkit_tag") for o in bpy.data.objects)  # the carrier went too


def test_bake_matches_the_live_deformer_for_every_method():
    harness.open_fixture("04_messy_rig")
    obj = bpy.data.objects["Messy"]
    harness.bind(obj)
    paint_group(obj, "Mix", 0.3)
    obj.skinkit.blend_group = "Mix"
    frames = [5, 30]
    live = {}
    for method in ("LBS", "DQS", "BLEND", "COR"):
        obj.skinkit.method = method
        for f in frames:
            bpy.context.scene.frame_set(f)
            live[(method, f)] = harness.evaluated_positions(obj)
    src = bake.bake_source(obj)
    methods = ("LBS", "DQS", "BLEND", "COR")
    for f, out in bake.deform_frames([src], frames, methods):
        for m in methods:
            np.testing.assert_allclose(out[(obj.name, m)], live[(m, f)], atol=1e-5,
                                       err_msg="%s frame %d" % (m, f))
    bake.release(src)


harness.run(globals())
