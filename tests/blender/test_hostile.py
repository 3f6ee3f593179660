# SPDX-License-Identifier: GPL-3.0-or-later
"""Hostile files and input (docs/hardening.md lists them all). Each case
gives a clear message (the operator's error or the panel's status), does not
crash Blender, leaves the rest mesh and the weights as they were, and comes
back bit for bit from a save and reload."""

import os
import subprocess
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
    rest = harness.rest_positions(obj)
    weights = harness.vertex_weights(obj)
    assert harness.bind(obj) == {'FINISHED'}
    bpy.context.scene.frame_set(frame)
    assert np.abs(harness.evaluated_positions(obj) - rest).max() > 0.3
    return obj, bpy.data.objects["Armature"], rest, weights


# The statuses, word for word (a fragment such as 'Lower' would also match
# the text of an internal error about a KeyError('Lower')).
ARMATURE_MISSING = ("The armature of 'Tube' is missing from the scene (deleted?). Restore it, "
                    "Unbind, or Rebind to another armature.")
LOWER_MISSING = ("Bone 'Lower' is missing from armature 'Armature' (renamed or deleted). Press "
                 "Rebind to bind the current bones, or undo.")
NOT_AN_ARMATURE = ("The armature of 'Tube' is set to 'Tube', which is not an armature. Unbind, "
                   "or Rebind to an armature.")
DEFORMER_REMOVED = ("SkinKit's modifier on 'Tube' was removed or applied. Unbind to restore the "
                    "Armature modifier, or Rebind.")
LINKED = ("'Tube' is linked from 'character.blend', which Blender keeps read-only, so SkinKit "
          "cannot deform it live here; it shows the shape it was saved with. Bake a point cache "
          "in the library file, or Unbind there to use Blender's Armature modifier.")
ZERO_SCALE = "'Tube' or its armature has a zero scale"


def topology_changed(now):
    return ("The mesh topology of 'Tube' changed after binding (bound to 514 vertices, it has %d "
            "now). Press Rebind to bind the new mesh, or undo the edit." % now)


def assert_message_and_rest(obj, expected, rest):
    """The status is expected, word for word, and the mesh shows its rest
    shape, which is untouched."""
    harness.assert_status(obj, expected)
    np.testing.assert_array_equal(harness.rest_positions(obj), rest)
    np.testing.assert_allclose(harness.evaluated_positions(obj), rest, atol=1e-6)


def assert_refused_and_unchanged(obj, needle):
    """Bind fails with needle in its message and changes nothing of obj."""
    before = harness.snapshot(obj)
    harness.expect_error(lambda: harness.bind(obj), needle)
    harness.assert_same_snapshot(harness.snapshot(obj), before, "after a refused bind")
    assert not obj.skinkit.bound


def assert_matches_blender(obj, tolerance=1e-5):
    """SkinKit's shape equals Blender's Armature modifier now, LBS and DQS."""
    saved = obj.skinkit.method
    for method in ('LBS', 'DQS'):
        obj.skinkit.method = method
        got = harness.evaluated_positions(obj)
        truth = harness.armature_modifier_now(obj)
        diag = harness.bbox_diagonal(harness.rest_positions(obj))
        err = np.linalg.norm(got - truth, axis=1).max() / diag
        assert err < tolerance, (method, err)
    obj.skinkit.method = saved


# --- binding refused ---------------------------------------------------------

def test_bind_with_an_armature_modifier_without_armature():
    harness.open_fixture("01_bend_tube")
    obj = bpy.data.objects["Tube"]
    next(m for m in obj.modifiers if m.type == 'ARMATURE').object = None
    assert_refused_and_unchanged(obj, "no Armature modifier with an armature")
    harness.assert_exact_round_trip(obj)


def test_bind_with_only_non_deform_bones():
    harness.open_fixture("01_bend_tube")
    obj = bpy.data.objects["Tube"]
    for bone in bpy.data.objects["Armature"].data.bones:
        bone.use_deform = False
    assert_refused_and_unchanged(obj, "deform bone")
    harness.assert_exact_round_trip(obj)


def test_bind_an_empty_mesh():
    harness.open_fixture("01_bend_tube")
    obj = bpy.data.objects["Tube"]
    obj.data.clear_geometry()
    assert_refused_and_unchanged(obj, "no vertices")
    harness.assert_exact_round_trip(obj)


def test_bind_refuses_armature_modifier_settings_it_cannot_follow():
    cases = [
        ("Bone Envelopes", lambda m: setattr(m, "use_bone_envelopes", True)),
        ("Vertex Groups off", lambda m: setattr(m, "use_vertex_groups", False)),
        ("vertex group mask", lambda m: setattr(m, "vertex_group", "Lower")),
        ("Multi Modifier", lambda m: setattr(m, "use_multi_modifier", True)),
    ]
    for needle, change in cases:
        harness.open_fixture("01_bend_tube")
        obj = bpy.data.objects["Tube"]
        change(next(m for m in obj.modifiers if m.type == 'ARMATURE'))
        assert_refused_and_unchanged(obj, needle)
    harness.assert_exact_round_trip(obj)


def test_a_library_override_of_a_linked_character_binds_and_deforms_in_the_shot():
    harness.open_fixture("01_bend_tube")
    harness.link_into_new_file(["Tube", "Armature"])
    override = bpy.data.objects["Tube"].override_create(remap_local_usages=True)
    assert override is not None and override.override_library is not None
    # The override's mesh stays linked: SkinKit deforms through its own local
    # carrier and never writes the linked mesh.
    mesh = override.data
    assert mesh.library is not None
    attributes = sorted(a.name for a in mesh.attributes)
    rest = harness.rest_positions(override)
    assert harness.bind(override) == {'FINISHED'}
    assert override.skinkit.carrier.library is None
    for frame in (12, 20):
        bpy.context.scene.frame_set(frame)
        assert live.status(override) == ""
        posed = harness.evaluated_positions(override)
        np.testing.assert_allclose(posed, harness.armature_modifier_now(override), atol=1e-5)
        assert np.abs(posed - rest).max() > 0.3
    assert sorted(a.name for a in mesh.attributes) == attributes
    np.testing.assert_array_equal(harness.rest_positions(override), rest)
    reopened = harness.assert_exact_round_trip(override, frame=20)
    assert reopened.skinkit.bound and reopened.override_library is not None


def test_bind_a_linked_mesh_is_refused_and_a_linked_armature_works():
    harness.open_fixture("01_bend_tube")
    harness.link_into_new_file(["Tube", "Armature"])
    linked = bpy.data.objects["Tube"]
    assert linked.library is not None
    harness.expect_error(lambda: harness.bind(linked), "linked from a library")
    # A local mesh skinned to the read-only, linked armature binds and follows
    # the library's animation.
    arm = bpy.data.objects["Armature"]
    mesh = linked.data.copy()
    local = bpy.data.objects.new("LocalTube", mesh)
    bpy.context.scene.collection.objects.link(local)
    # Vertex groups live on the mesh since 3.0: the copy has the weights.
    assert [g.name for g in local.vertex_groups] == [g.name for g in linked.vertex_groups]
    local.modifiers.new("Armature", 'ARMATURE').object = arm
    bpy.context.scene.frame_set(20)
    rest = harness.rest_positions(local)
    truth = harness.evaluated_positions(local)
    assert np.abs(truth - rest).max() > 0.3
    assert harness.bind(local) == {'FINISHED'}
    bpy.context.scene.frame_set(1)
    bpy.context.scene.frame_set(20)
    np.testing.assert_allclose(harness.evaluated_positions(local), truth, atol=1e-5)
    assert live.status(local) == ""
    harness.assert_exact_round_trip(local, frame=20)


def test_a_mesh_bound_in_a_library_then_linked_into_a_shot():
    # Linked data is read-only in Blender (writes to it are dropped), so the
    # live deformer cannot follow the shot's animation: it must say so, not
    # silently show a frozen pose.
    obj, _, rest, _ = bound_tube(frame=20)
    saved_shape = harness.evaluated_positions(obj)
    harness.link_into_new_file(["Tube", "Armature"], "character")
    obj = bpy.data.objects["Tube"]
    assert obj.library is not None and obj.skinkit.bound
    for frame in (1, 20):
        bpy.context.scene.frame_set(frame)
        harness.assert_status(obj, LINKED)
        np.testing.assert_array_equal(harness.rest_positions(obj), rest)
        np.testing.assert_allclose(harness.evaluated_positions(obj), saved_shape, atol=1e-6)
    obj = harness.assert_exact_round_trip(obj)
    harness.assert_status(obj, LINKED)


# --- the rig changes after binding ----------------------------------------------

def test_armature_deleted_after_bind():
    obj, arm, rest, weights = bound_tube()
    bpy.data.objects.remove(arm)
    bpy.context.view_layer.update()
    assert_message_and_rest(obj, ARMATURE_MISSING, rest)
    obj = harness.assert_exact_round_trip(obj)
    assert_message_and_rest(obj, ARMATURE_MISSING, rest)
    assert harness.vertex_weights(obj) == weights


def test_armature_renamed_after_bind():
    obj, arm, rest, _ = bound_tube()
    arm.name = "Renamed Rig"
    arm.data.name = "Renamed Data"
    bpy.context.scene.frame_set(12)
    assert live.status(obj) == ""
    assert_matches_blender(obj)
    obj = harness.assert_exact_round_trip(obj)
    assert obj.skinkit.armature.name == "Renamed Rig"
    assert_matches_blender(obj)


def test_bone_deleted_after_bind():
    obj, arm, rest, weights = bound_tube()
    harness.select_only(arm)
    bpy.ops.object.mode_set(mode='EDIT')
    arm.data.edit_bones.remove(arm.data.edit_bones["Lower"])
    bpy.ops.object.mode_set(mode='OBJECT')
    bpy.context.view_layer.update()
    assert_message_and_rest(obj, LOWER_MISSING, rest)
    bpy.context.scene.frame_set(8)  # scrubbing on stays safe
    assert_message_and_rest(obj, LOWER_MISSING, rest)
    obj = harness.assert_exact_round_trip(obj)
    assert_message_and_rest(obj, LOWER_MISSING, rest)
    assert harness.vertex_weights(obj) == weights


def test_bone_renamed_after_bind_survives_save_and_reload():
    obj, arm, rest, _ = bound_tube()
    arm.data.bones["Lower"].name = "Forearm"
    bpy.context.view_layer.update()
    assert_message_and_rest(obj, LOWER_MISSING, rest)
    obj = harness.assert_exact_round_trip(obj)
    assert_message_and_rest(obj, LOWER_MISSING, rest)


def test_armature_setting_pointed_at_a_mesh_by_a_script():
    obj, _, rest, _ = bound_tube()
    obj.skinkit.armature = obj  # the panel's picker refuses this; Python does not
    obj = harness.assert_exact_round_trip(obj)
    assert_message_and_rest(obj, NOT_AN_ARMATURE, rest)
    harness.select_only(obj)
    assert bpy.ops.skinkit.rebind() == {'FINISHED'}  # from the Armature modifier again
    assert live.status(obj) == "" and obj.skinkit.armature.name == "Armature"
    assert_matches_blender(obj)


def test_unbind_after_the_armature_modifier_or_the_node_group_was_deleted():
    obj, arm, rest, _ = bound_tube()
    obj.modifiers.remove(obj.modifiers[obj.skinkit.armature_modifier])
    bpy.context.view_layer.update()
    harness.select_only(obj)
    assert bpy.ops.skinkit.unbind() == {'FINISHED'}
    # Unbind puts back what binding took over: an Armature modifier on the rig.
    assert [(m.type, m.object) for m in obj.modifiers] == [('ARMATURE', arm)]
    assert obj.modifiers[0].show_viewport and obj.modifiers[0].show_render
    np.testing.assert_array_equal(harness.rest_positions(obj), rest)

    # Renamed and switched on again by hand, it is not added a second time.
    assert harness.bind(obj) == {'FINISHED'}
    mod = obj.modifiers[obj.skinkit.armature_modifier]
    mod.name, mod.show_viewport = "Mine", True
    assert bpy.ops.skinkit.unbind() == {'FINISHED'}
    assert [(m.name, m.type) for m in obj.modifiers] == [("Mine", 'ARMATURE')]

    assert harness.bind(obj) == {'FINISHED'}
    bpy.data.node_groups.remove(obj.modifiers[obj.skinkit.deformer_modifier].node_group)
    bpy.context.view_layer.update()
    assert_message_and_rest(obj, DEFORMER_REMOVED, rest)
    obj = harness.assert_exact_round_trip(obj)
    harness.select_only(obj)
    assert bpy.ops.skinkit.unbind() == {'FINISHED'}
    assert [m.type for m in obj.modifiers] == ['ARMATURE'] and obj.modifiers[0].show_viewport


def test_an_unexpected_error_in_the_handler_is_contained_and_reported():
    """The safety net itself: an exception SkinKit did not foresee, inside
    the frame-change handler, never reaches Blender; it prints its
    traceback, the status says "internal error", the mesh shows its rest
    shape, and the next good frame heals it."""
    obj, _, rest, _ = bound_tube()
    original = live._deform

    def broken(*args, **kwargs):
        raise ZeroDivisionError("provoked by the test")
    live._deform = broken
    try:
        with harness.expect_traceback("ZeroDivisionError: provoked by the test"):
            bpy.context.scene.frame_set(7)
        harness.assert_status(obj, "SkinKit internal error on 'Tube': provoked by the test")
        np.testing.assert_allclose(harness.evaluated_positions(obj), rest, atol=1e-6)
    finally:
        live._deform = original
    bpy.context.scene.frame_set(8)
    assert live.status(obj) == ""
    assert_matches_blender(obj)


# --- the mesh changes after binding --------------------------------------------

def test_vertices_added_after_bind():
    obj, _, _, _ = bound_tube()
    harness.edit_mesh(obj, lambda bm: bm.verts.new((0.0, 0.0, 5.0)))
    rest = harness.rest_positions(obj)  # the user's edit is kept, not undone
    assert rest.shape[0] == len(obj.data.vertices)
    assert_message_and_rest(obj, topology_changed(515), rest)
    obj = harness.assert_exact_round_trip(obj)
    assert_message_and_rest(obj, topology_changed(515), rest)


def test_vertices_removed_after_bind():
    obj, _, _, _ = bound_tube()
    harness.edit_mesh(obj, lambda bm: bmesh.ops.delete(bm, geom=bm.verts[:10], context='VERTS'))
    rest = harness.rest_positions(obj)
    assert_message_and_rest(obj, topology_changed(504), rest)
    obj = harness.assert_exact_round_trip(obj)
    assert_message_and_rest(obj, topology_changed(504), rest)


def test_mesh_emptied_after_bind():
    obj, _, _, _ = bound_tube()
    obj.data.clear_geometry()
    bpy.context.view_layer.update()
    harness.assert_status(obj, topology_changed(0))
    assert len(harness.evaluated_positions(obj)) == 0
    bpy.context.scene.frame_set(5)
    obj = harness.assert_exact_round_trip(obj)
    harness.assert_status(obj, topology_changed(0))
    harness.select_only(obj)
    harness.expect_error(lambda: bpy.ops.skinkit.rebind(), "no vertices")
    assert obj.skinkit.bound  # a failed Rebind keeps the binding


# --- unusual but valid rigs -----------------------------------------------------

def test_negative_object_scale():
    harness.open_fixture("01_bend_tube")
    obj = bpy.data.objects["Tube"]
    arm = bpy.data.objects["Armature"]
    obj.scale = (-1.0, 1.0, 1.0)   # mirrored mesh object
    arm.scale = (1.0, -1.5, 1.0)   # and a mirrored, scaled armature
    assert harness.bind(obj) == {'FINISHED'}
    for frame in (8, 20):
        bpy.context.scene.frame_set(frame)
        assert live.status(obj) == ""
        assert_matches_blender(obj)
    harness.assert_exact_round_trip(obj, frame=20)


def test_a_bone_scaled_to_nothing():
    # Rigs hide parts by scaling a bone to zero; Blender deforms that, so
    # must SkinKit, in every method (it used to refuse DQS, BLEND and COR).
    obj, arm, rest, _ = bound_tube(frame=12)
    pb = arm.pose.bones["Lower"]
    for scale in ((0.0, 0.0, 0.0), (1.0, 0.0, 1.0), (0.0, 1.0, 1.0)):
        pb.scale = scale
        bpy.context.view_layer.update()
        for method in ('BLEND', 'COR'):
            obj.skinkit.method = method
            assert live.status(obj) == "", live.status(obj)
            assert np.isfinite(harness.evaluated_positions(obj)).all()
        if scale == (0.0, 0.0, 0.0):  # where Blender's own split is well defined
            assert_matches_blender(obj)
        obj.skinkit.method = 'LBS'
    harness.assert_exact_round_trip(obj)


def test_object_scaled_to_zero_after_bind():
    obj, arm, rest, _ = bound_tube()
    for name in ("Tube", "Armature"):
        bpy.data.objects[name].scale = (0.0, 0.0, 0.0)
        bpy.context.view_layer.update()
        assert_message_and_rest(obj, ZERO_SCALE, rest)
        obj = harness.assert_exact_round_trip(obj)
        bpy.data.objects[name].scale = (1.0, 1.0, 1.0)  # and back: it heals without Rebind
        bpy.context.view_layer.update()
        assert live.status(obj) == ""
        assert_matches_blender(obj)


def huge_rig(num_bones):
    """A strip mesh along x skinned to a chain of num_bones bones, two per vertex column."""
    scene = bpy.context.scene
    arm = bpy.data.objects.new("Huge", bpy.data.armatures.new("Huge"))
    scene.collection.objects.link(arm)
    harness.select_only(arm)
    bpy.ops.object.mode_set(mode='EDIT')
    step = 0.01
    parent = None
    for i in range(num_bones):  # one long connected chain
        eb = arm.data.edit_bones.new("B%05d" % i)
        eb.head = (i * step, 0.0, 0.0)
        eb.tail = ((i + 1) * step, 0.0, 0.0)
        eb.parent, eb.use_connect = parent, parent is not None
        parent = eb
    bpy.ops.object.mode_set(mode='OBJECT')
    columns = num_bones + 1
    verts = [(c * step, y, 0.0) for c in range(columns) for y in (-0.02, 0.02)]
    faces = [(2 * c, 2 * c + 2, 2 * c + 3, 2 * c + 1) for c in range(columns - 1)]
    mesh = bpy.data.meshes.new("Strip")
    mesh.from_pydata(verts, [], faces)
    obj = bpy.data.objects.new("Strip", mesh)
    scene.collection.objects.link(obj)
    groups = [obj.vertex_groups.new(name="B%05d" % i) for i in range(num_bones)]
    for c in range(columns):
        ids = [2 * c, 2 * c + 1]
        if c < num_bones:
            groups[c].add(ids, 0.6, 'REPLACE')
        if c > 0:
            groups[c - 1].add(ids, 0.4 if c < num_bones else 1.0, 'REPLACE')
    obj.modifiers.new("Armature", 'ARMATURE').object = arm
    return obj, arm


def test_a_5000_bone_armature():
    harness.factory_reset()
    obj, arm = huge_rig(5000)
    rest = harness.rest_positions(obj)
    assert harness.bind(obj) == {'FINISHED'}
    assert len(obj.skinkit.bones) == 5000
    for i in range(0, 5000, 250):
        pb = arm.pose.bones["B%05d" % i]
        pb.rotation_mode = 'XYZ'
        pb.rotation_euler = (0.3, 0.0, 0.05)
    bpy.context.view_layer.update()
    assert np.abs(harness.evaluated_positions(obj) - rest).max() > 1.0
    assert_matches_blender(obj, tolerance=1e-4)
    harness.assert_exact_round_trip(obj)


# --- the file without the add-on ----------------------------------------------------

WITHOUT_ADDON = '''
import sys, bpy
import numpy as np
out, resaved = sys.argv[sys.argv.index("--") + 1:]
assert "skinkit" not in bpy.context.preferences.addons, "the add-on must be off here"
obj = bpy.data.objects["Tube"]
co = np.empty(len(obj.data.vertices) * 3, dtype=np.float32)
obj.data.vertices.foreach_get("co", co)
np.save(out, co.reshape(-1, 3))
bpy.context.scene.frame_set(10)
shown = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
assert len(shown.vertices) == len(obj.data.vertices)
assert all(all(map(np.isfinite, v.co)) for v in shown.vertices), "a broken shape without SkinKit"
bpy.ops.wm.save_as_mainfile(filepath=resaved)
print("WITHOUT-ADDON-OK")
'''


def test_file_opened_without_the_addon_then_with_it():
    obj, _, rest, weights = bound_tube(frame=20)
    obj.skinkit.method = 'DQS'
    bpy.context.scene.frame_set(10)
    before = harness.snapshot(obj)
    bpy.context.scene.frame_set(20)
    saved = harness.temp_blend("with_addon")
    bpy.ops.wm.save_as_mainfile(filepath=saved)
    folder = os.path.dirname(saved)
    script = os.path.join(folder, "without_addon.py")
    with open(script, "w") as f:
        f.write(WITHOUT_ADDON)
    rest_out = os.path.join(folder, "rest.npy")
    resaved = os.path.join(folder, "resaved.blend")
    env = dict(os.environ)
    env.pop("BLENDER_USER_SCRIPTS", None)  # no add-on path at all: as on another machine
    run = subprocess.run(harness.blender_command(script, [rest_out, resaved], blend=saved),
                         capture_output=True, text=True, env=env, timeout=300)
    log = run.stdout + run.stderr
    assert run.returncode == 0 and "WITHOUT-ADDON-OK" in log, log
    assert "Traceback" not in log, log
    np.testing.assert_array_equal(np.load(rest_out), rest.astype(np.float32))
    # Saved again by a Blender without SkinKit, then opened with it: all there.
    harness.factory_reset()
    bpy.ops.wm.open_mainfile(filepath=resaved)
    obj = bpy.data.objects["Tube"]
    assert bpy.context.scene.frame_current == 10
    harness.assert_same_snapshot(harness.snapshot(obj), before, "resaved without the add-on")
    assert harness.vertex_weights(obj) == weights
    assert_matches_blender(obj)


harness.run(globals())
