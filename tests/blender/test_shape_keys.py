# SPDX-License-Identifier: GPL-3.0-or-later
"""A mesh with animated shape keys (one masked by a vertex group, one relative
to another key, one muted): SkinKit skins the shape-keyed mesh exactly as the
Armature modifier does, live and in the bake path."""

import os
import sys

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import harness  # noqa: E402

from skinkit.blender.features.bake import bake  # noqa: E402


def tube_with_shape_keys():
    harness.open_fixture("01_bend_tube")
    obj = bpy.data.objects["Tube"]
    basis = obj.shape_key_add(name="Basis")
    bulge = obj.shape_key_add(name="Bulge", from_mix=False)
    rest = harness.rest_positions(obj)
    co = rest.copy()
    # Swell at the elbow in Y and Z: the tube bends about X, so a swell along X
    # alone would survive a wrong rest shape unnoticed.
    swell = 0.6 * np.exp(-((rest[:, 2] - 1.2) / 0.3) ** 2)
    co[:, 1] *= 1.0 + swell
    co[:, 2] += 0.3 * swell
    bulge.data.foreach_set("co", co.astype(np.float32).reshape(-1))
    flat = obj.shape_key_add(name="Flat", from_mix=False)
    co2 = co.copy()
    co2[:, 1] *= 0.5
    flat.data.foreach_set("co", co2.astype(np.float32).reshape(-1))
    flat.relative_key = bulge  # a key relative to another key
    mask = obj.vertex_groups.new(name="FlatMask")
    mask.add([i for i in range(len(rest)) if rest[i, 2] > 1.0], 0.7, 'REPLACE')
    flat.vertex_group = "FlatMask"
    muted = obj.shape_key_add(name="Muted", from_mix=False)
    muted.data.foreach_set("co", (rest * 3.0).astype(np.float32).reshape(-1))
    muted.value = 1.0
    muted.mute = True
    for frame, b, f in ((1, 0.0, 0.0), (12, 1.0, 0.3), (24, 0.5, 1.0)):
        bulge.value, flat.value = b, f
        bulge.keyframe_insert("value", frame=frame)
        flat.keyframe_insert("value", frame=frame)
    assert basis == obj.data.shape_keys.reference_key
    return obj


def test_live_deformer_skins_the_shape_keyed_mesh():
    obj = tube_with_shape_keys()
    worst = harness.max_errors(obj, [1, 6, 12, 18, 24])
    print("shape keys: max error LBS %.2e, DQS %.2e" % (worst["LBS"], worst["DQS"]))
    assert worst["LBS"] < 1e-5 and worst["DQS"] < 1e-4, worst
    # Changing a key value with the pose unchanged updates too, as Blender does.
    bpy.context.scene.frame_set(24)
    before = harness.evaluated_positions(obj)
    obj.data.shape_keys.animation_data_clear()
    obj.data.shape_keys.key_blocks["Bulge"].value = 0.0
    bpy.context.view_layer.update()
    after = harness.evaluated_positions(obj)
    assert np.abs(after - before).max() > 0.01
    np.testing.assert_allclose(after, harness.armature_modifier_now(obj), atol=1e-5)


def test_pinned_muted_and_unmasked_keys_follow_blender():
    obj = tube_with_shape_keys()
    assert harness.bind(obj) == {'FINISHED'}
    bpy.context.scene.frame_set(18)
    keys = obj.data.shape_keys.key_blocks
    obj.show_only_shape_key = True
    obj.active_shape_key_index = list(keys).index(keys["Flat"])
    errors = []
    for label in ("pinned key", "pinned muted key", "mask group deleted", "key removed",
                  "key added", "keys cleared"):
        if label == "pinned muted key":
            keys["Flat"].mute = True
        elif label == "mask group deleted":
            obj.show_only_shape_key = False
            keys["Flat"].mute = False
            obj.vertex_groups.remove(obj.vertex_groups["FlatMask"])  # Blender: no mask at all
        elif label == "key removed":
            obj.shape_key_remove(keys["Muted"])
        elif label == "key added":
            extra = obj.shape_key_add(name="Extra", from_mix=False)
            co = np.empty(len(obj.data.vertices) * 3, dtype=np.float32)
            extra.data.foreach_get("co", co)
            co[2::3] += 0.2
            extra.data.foreach_set("co", co)
            extra.value = 1.0
        elif label == "keys cleared":
            obj.shape_key_clear()
        bpy.context.view_layer.update()
        got = harness.evaluated_positions(obj)
        err = np.abs(got - harness.armature_modifier_now(obj)).max()
        errors.append((label, err))
    print("shape-key cases:", ", ".join("%s %.1e" % c for c in errors))
    assert all(err < 1e-5 for _, err in errors), errors


def test_bake_skins_the_shape_keyed_mesh():
    obj = tube_with_shape_keys()
    frames = [1, 12, 24]
    truth = harness.armature_modifier_truth(obj, False, frames)
    src = bake.bake_source(obj)
    got = {f: out[(obj.name, "LBS")].copy() for f, out in bake.deform_frames([src], frames, ["LBS"])}
    src.close()
    for f in frames:
        np.testing.assert_allclose(got[f], truth[f], atol=1e-5)


harness.run(globals())
