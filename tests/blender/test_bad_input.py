# SPDX-License-Identifier: GPL-3.0-or-later
"""Bad input after binding: a clear message, the mesh at rest, no crash, and
a way back (Rebind or undoing the change)."""

import os
import sys

import bmesh
import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import harness  # noqa: E402

from skinkit.blender.deformer import live  # noqa: E402


def bound_tube(frame=20):
    harness.open_fixture("01_bend_tube")
    obj = bpy.data.objects["Tube"]
    harness.bind(obj)
    bpy.context.scene.frame_set(frame)
    assert np.abs(harness.evaluated_positions(obj) - harness.rest_positions(obj)).max() > 0.3
    return obj, bpy.data.objects["Armature"]


# The statuses, word for word (a fragment such as 'Lower' would also match
# the text of an internal error about a KeyError('Lower')).
ARMATURE_MISSING = ("The armature of 'Tube' is missing from the scene (deleted?). Restore it, "
                    "Unbind, or Rebind to another armature.")
LOWER_MISSING = ("Bone 'Lower' is missing from armature 'Armature' (renamed or deleted). Press "
                 "Rebind to bind the current bones, or undo.")


def topology_changed(what):
    return ("The mesh topology of 'Tube' changed after binding (%s). Press Rebind to bind the "
            "new mesh, or undo the edit." % what)


def assert_at_rest_with_message(obj, expected):
    harness.assert_status(obj, expected)
    np.testing.assert_allclose(harness.evaluated_positions(obj), harness.rest_positions(obj),
                               atol=1e-6)


def test_topology_changed_after_bind():
    obj, _ = bound_tube()
    harness.edit_mesh(obj, lambda bm: bmesh.ops.delete(bm, geom=[bm.verts[5]], context='VERTS'))
    assert_at_rest_with_message(obj, topology_changed("bound to 514 vertices, it has 513 now"))
    bpy.context.scene.frame_set(10)  # scrubbing on keeps it safe
    assert_at_rest_with_message(obj, topology_changed("bound to 514 vertices, it has 513 now"))
    bpy.context.view_layer.objects.active = obj
    assert bpy.ops.skinkit.rebind() == {'FINISHED'}
    assert live.status(obj) == ""
    assert np.abs(harness.evaluated_positions(obj) - harness.rest_positions(obj)).max() > 0.1


def test_topology_changed_in_edit_mode():
    obj, _ = bound_tube()
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.mode_set(mode='EDIT')
    bpy.ops.mesh.select_all(action='SELECT')
    # Same counts of everything, vertices in another order: counts alone
    # would not notice, and per-vertex bind data would be scrambled.
    bpy.ops.mesh.sort_elements(type='REVERSE', elements={'VERT'})
    bpy.ops.object.mode_set(mode='OBJECT')
    bpy.context.view_layer.update()
    assert_at_rest_with_message(
        obj, topology_changed("vertices, edges or faces were added, removed or reordered"))


def test_flipping_normals_is_not_a_topology_change():
    obj, _ = bound_tube()
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.mode_set(mode='EDIT')
    bpy.ops.mesh.select_all(action='SELECT')
    bpy.ops.mesh.flip_normals()
    bpy.ops.object.mode_set(mode='OBJECT')
    bpy.context.view_layer.update()
    assert live.status(obj) == ""
    assert np.abs(harness.evaluated_positions(obj) - harness.rest_positions(obj)).max() > 0.3


def test_edited_rest_shape_is_picked_up_after_edit_mode():
    obj, _ = bound_tube()
    # In Edit Mode the deformer is off, so the edit shows as it is made.
    assert not obj.modifiers[obj.skinkit.deformer_modifier].show_in_editmode
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.mode_set(mode='EDIT')
    bm = bmesh.from_edit_mesh(obj.data)
    for v in bm.verts:
        v.co.x *= 1.5  # same topology, new rest shape
    bmesh.update_edit_mesh(obj.data)
    bpy.ops.object.mode_set(mode='OBJECT')
    bpy.context.scene.frame_set(12)
    got = harness.evaluated_positions(obj)
    assert live.status(obj) == ""
    np.testing.assert_allclose(got, harness.armature_modifier_now(obj), atol=1e-5)


def test_rest_during_an_error_includes_shape_keys_and_survives_a_lost_carrier():
    harness.open_fixture("01_bend_tube")
    obj = bpy.data.objects["Tube"]
    swell, keyed = harness.add_shape_key(obj, "Swell", harness.scale_axis(0, 1.8))
    swell.value = 0.5
    harness.bind(obj)
    bpy.context.scene.frame_set(20)
    bpy.data.objects["Armature"].data.bones["Lower"].name = "Other"
    bpy.context.view_layer.update()
    basis = harness.rest_positions(obj)
    expected = basis + 0.5 * (keyed - basis)
    np.testing.assert_allclose(harness.evaluated_positions(obj), expected, atol=1e-5)
    swell.value = 1.0  # a key changed during the error shows too
    bpy.context.view_layer.update()
    np.testing.assert_allclose(harness.evaluated_positions(obj), keyed, atol=1e-5)
    bpy.data.objects.remove(obj.skinkit.carrier)  # a script deleted SkinKit's carrier
    bpy.context.view_layer.update()  # the input shown, not all vertices at the origin
    np.testing.assert_allclose(harness.evaluated_positions(obj), keyed, atol=1e-5)


def test_armature_deleted():
    obj, arm = bound_tube()
    bpy.data.objects.remove(arm)
    bpy.context.view_layer.update()
    assert_at_rest_with_message(obj, ARMATURE_MISSING)
    bpy.context.scene.frame_set(3)
    assert_at_rest_with_message(obj, ARMATURE_MISSING)


def test_armature_unlinked_from_scene():
    obj, arm = bound_tube()
    bpy.context.scene.collection.objects.unlink(arm)
    bpy.context.view_layer.update()
    assert_at_rest_with_message(obj, ARMATURE_MISSING)


def test_bone_renamed_then_rebind():
    obj, arm = bound_tube()
    arm.data.bones["Lower"].name = "Forearm"
    bpy.context.view_layer.update()
    assert_at_rest_with_message(obj, LOWER_MISSING)
    bpy.context.scene.frame_set(15)
    assert_at_rest_with_message(obj, LOWER_MISSING)
    # Renaming the bone back heals the binding without user action.
    arm.data.bones["Forearm"].name = "Lower"
    bpy.context.view_layer.update()
    assert live.status(obj) == ""
    assert np.abs(harness.evaluated_positions(obj) - harness.rest_positions(obj)).max() > 0.3


def test_bad_weights_refuse_to_bind():
    harness.open_fixture("01_bend_tube")
    obj = bpy.data.objects["Tube"]
    before = [(m.name, m.show_viewport) for m in obj.modifiers]
    obj.vertex_groups["Lower"].add([3], float("nan"), 'REPLACE')
    # Blender 3.4 to 5.0 store the NaN as given; if a version ever sanitizes
    # it, this test must be rethought rather than pass without checking.
    assert not np.isfinite(obj.vertex_groups["Lower"].weight(3))
    harness.expect_error(lambda: harness.bind(obj), "invalid weight")
    assert not obj.skinkit.bound
    assert [(m.name, m.show_viewport) for m in obj.modifiers] == before


harness.run(globals())
