# SPDX-License-Identifier: GPL-3.0-or-later
"""The live deformer on the stacks artists have, against Blender's own
evaluation of the same stack (a copy of the object with the Armature
modifier deforming, in the same scene): modifiers before the Armature
modifier, meshes shared by several objects, leftover Armature modifiers,
hidden rigs, duplicates, appended characters, two scenes; and the user's
mesh data is never written."""

import os
import sys

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import harness  # noqa: E402

from skinkit.blender.data import stack  # noqa: E402
from skinkit.blender.deformer import live  # noqa: E402

TOL = 3e-6  # of the bounding-box diagonal


def humanoid():
    harness.open_fixture("03_humanoid")
    obj = bpy.data.objects["Body"]
    arm = next(m for m in obj.modifiers if m.type == 'ARMATURE').object
    arm.animation_data_clear()  # poses below are set by hand
    return obj, arm


def reference(obj, name="Reference"):
    """A copy of obj (its own copy of the mesh, the same modifier stack, the
    Armature modifier deforming): Blender's answer, evaluated beside obj."""
    ref = obj.copy()
    ref.data = obj.data.copy()
    ref.name = name
    for collection in obj.users_collection:
        collection.objects.link(ref)
    return ref


def pose_randomly(arm, seed, angle=0.6):
    rng = np.random.default_rng(seed)
    for pb in arm.pose.bones:
        pb.rotation_mode = 'QUATERNION'
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        half = 0.5 * angle * rng.uniform(-1, 1)
        pb.rotation_quaternion = (np.cos(half), *(np.sin(half) * axis))
    bpy.context.view_layer.update()


def assert_equal_to(obj, ref, what):
    assert live.status(obj) == "", "%s: %s" % (what, live.status(obj))
    got, want = harness.evaluated_positions(obj), harness.evaluated_positions(ref)
    assert got.shape == want.shape, (what, got.shape, want.shape)
    diag = harness.bbox_diagonal(want)
    err = np.linalg.norm(got - want, axis=1).max() / diag
    assert err < TOL, "%s: %.3g of the size from Blender's own stack" % (what, err)
    return err


def undeformed(ref):
    """ref's stack evaluated with its Armature modifier off."""
    mod = next(m for m in ref.modifiers if m.type == 'ARMATURE' and m.object is not None)
    mod.show_viewport = False
    out = harness.evaluated_positions(ref)
    mod.show_viewport = True
    return out


def assert_follows_blender(obj, ref, arm, what, seeds=(1, 2, 3)):
    for method in ('LBS', 'DQS'):
        obj.skinkit.method = method
        next(m for m in ref.modifiers if m.type == 'ARMATURE' and m.object is not None) \
            .use_deform_preserve_volume = method == 'DQS'
        for seed in seeds:
            pose_randomly(arm, seed)
            assert_equal_to(obj, ref, "%s, %s, pose %d" % (what, method, seed))
    # The poses moved the mesh: equal to Blender's is not equal to the rest.
    want = harness.evaluated_positions(ref)
    assert np.abs(want - undeformed(ref)).max() > 1e-2 * harness.bbox_diagonal(want)


def mesh_state(mesh):
    """What the live result must never write: the mesh's attributes (names)
    and every vertex position."""
    co = np.empty(len(mesh.vertices) * 3, dtype=np.float32)
    mesh.vertices.foreach_get("co", co)
    return sorted(a.name for a in mesh.attributes), co.tobytes()


def move_first(obj, name):
    with bpy.context.temp_override(object=obj, active_object=obj):
        bpy.ops.object.modifier_move_to_index(modifier=name, index=0)


def test_mirror_before_the_armature_modifier_equals_blenders_stack():
    obj, arm = humanoid()
    mirror = obj.modifiers.new("Mirror", 'MIRROR')
    mirror.use_mirror_vertex_groups = True
    mirror.use_mirror_merge = False
    move_first(obj, "Mirror")
    obj.modifiers.new("Subdivision", 'SUBSURF').levels = 1  # after SkinKit's: evaluated too
    ref = reference(obj)
    before = mesh_state(obj.data)
    assert harness.bind(obj) == {'FINISHED'}, live.status(obj)
    assert obj.skinkit.vertex_count == 2 * len(obj.data.vertices)
    assert_follows_blender(obj, ref, arm, "Mirror > Armature > Subdivision")
    assert mesh_state(obj.data) == before, "the user's mesh was written"


def test_array_and_weld_before_the_armature_modifier():
    obj, arm = humanoid()
    array = obj.modifiers.new("Array", 'ARRAY')
    array.count = 2
    move_first(obj, "Array")
    ref = reference(obj)
    assert harness.bind(obj) == {'FINISHED'}, live.status(obj)
    assert_follows_blender(obj, ref, arm, "Array > Armature", seeds=(4,))


def test_animated_or_object_following_modifier_before_is_refused_clearly():
    obj, arm = humanoid()
    mirror = obj.modifiers.new("Mirror", 'MIRROR')
    move_first(obj, "Mirror")
    mirror.mirror_object = arm
    harness.select_only(obj)
    harness.expect_error(lambda: bpy.ops.skinkit.bind(),
                         "Modifier 'Mirror' before Armature modifier 'Armature' follows object")
    mirror.mirror_object = None
    mirror.keyframe_insert("use_axis", index=1, frame=1)
    harness.expect_error(lambda: bpy.ops.skinkit.bind(), "is animated")
    assert not obj.skinkit.bound and stack.deformer_modifier(obj) is None


def test_a_mesh_shared_by_several_objects_deforms_per_object():
    obj, arm = humanoid()
    second = obj.copy()  # shares obj's mesh
    second.name = "Body.Second"
    obj.users_collection[0].objects.link(second)
    second.location.x += 1.5
    second.rotation_euler.z = 0.7
    assert obj.data.users >= 2
    refs = [reference(o, o.name + " Reference") for o in (obj, second)]
    before = mesh_state(obj.data)
    harness.select_only(obj)
    second.select_set(True)
    assert bpy.ops.skinkit.bind() == {'FINISHED'}
    assert obj.skinkit.carrier is not None and second.skinkit.carrier is not None
    assert obj.skinkit.carrier != second.skinkit.carrier
    for seed in (5, 6):
        pose_randomly(arm, seed)
        for o, ref in zip((obj, second), refs):
            assert_equal_to(o, ref, "%s, pose %d" % (o.name, seed))
    assert mesh_state(obj.data) == before


def test_an_armature_modifier_without_an_armature_is_ignored():
    obj, arm = humanoid()
    leftover = obj.modifiers.new("Leftover", 'ARMATURE')
    move_first(obj, "Leftover")
    ref = reference(obj)
    assert harness.bind(obj) == {'FINISHED'}, live.status(obj)
    assert_follows_blender(obj, ref, arm, "leftover Armature modifier", seeds=(7,))
    assert obj.modifiers.get("Leftover") is not None  # left as it was


def test_two_armature_modifiers_that_deform_are_named_in_one_message():
    obj, arm = humanoid()
    other = obj.modifiers.new("Second Armature", 'ARMATURE')
    other.object = arm
    harness.select_only(obj)
    harness.expect_error(lambda: bpy.ops.skinkit.bind(),
                         "has more than one Armature modifier that deforms it ('Armature' and "
                         "'Second Armature')")


def test_a_rig_hidden_or_excluded_still_drives_the_mesh():
    obj, arm = humanoid()
    ref = reference(obj)
    assert harness.bind(obj) == {'FINISHED'}
    arm.hide_viewport = True
    arm.hide_render = True
    pose_randomly(arm, 8)
    assert_equal_to(obj, ref, "rig hidden")
    collection = bpy.data.collections.new("Rig")
    bpy.context.scene.collection.children.link(collection)
    for c in list(arm.users_collection):
        c.objects.unlink(arm)
    collection.objects.link(arm)
    bpy.context.view_layer.layer_collection.children["Rig"].exclude = True
    pose_randomly(arm, 9)
    assert_equal_to(obj, ref, "rig's collection excluded")


def test_weights_edited_by_scripts_and_tools_are_followed_at_once():
    obj, arm = humanoid()
    ref = reference(obj)
    assert harness.bind(obj) == {'FINISHED'}
    pose_randomly(arm, 10)
    assert_equal_to(obj, ref, "bound")
    rng = np.random.default_rng(0)
    picked = [int(i) for i in rng.choice(len(obj.data.vertices), 200, replace=False)]
    for o in (obj, ref):  # a script in Object Mode, on both
        group = o.vertex_groups[1]
        group.add(picked, 0.8, 'REPLACE')
    bpy.context.view_layer.update()
    assert_equal_to(obj, ref, "weights set by a script")
    for o in (obj, ref):
        harness.select_only(o)
        bpy.ops.object.vertex_group_normalize_all(lock_active=False)
    bpy.context.view_layer.update()
    assert_equal_to(obj, ref, "Normalize All")


def test_a_vertex_group_renamed_or_deleted_shows_a_message_and_the_rest_shape():
    obj, arm = humanoid()
    assert harness.bind(obj) == {'FINISHED'}
    pose_randomly(arm, 11)
    name = obj.skinkit.bones[0].name
    obj.vertex_groups[name].name = name + " renamed"
    bpy.context.view_layer.update()
    assert live.status(obj) == ("Vertex group '%s' is missing: its bone's group was renamed or "
                                "deleted. Press Rebind." % name), live.status(obj)
    np.testing.assert_array_equal(harness.evaluated_positions(obj), harness.rest_positions(obj))
    obj.vertex_groups[name + " renamed"].name = name
    bpy.context.view_layer.update()
    assert live.status(obj) == ""


def test_transforms_applied_after_binding_are_followed():
    obj, arm = humanoid()
    obj.rotation_euler.z = 0.4
    obj.scale = (1.2, 1.2, 1.2)
    ref = reference(obj)
    assert harness.bind(obj) == {'FINISHED'}
    for o in (obj, ref):
        harness.select_only(o)
        bpy.ops.object.transform_apply(location=False, rotation=True, scale=True)
    pose_randomly(arm, 12)
    assert_equal_to(obj, ref, "Apply Rotation & Scale")


def test_a_modifier_moved_above_or_a_new_armature_gives_a_message():
    obj, arm = humanoid()
    assert harness.bind(obj) == {'FINISHED'}
    displace = obj.modifiers.new("Displace", 'DISPLACE')
    move_first(obj, "Displace")
    bpy.context.view_layer.update()
    assert live.status(obj).startswith("The modifiers before the Armature modifier of 'Body' "
                                       "changed after binding"), live.status(obj)
    obj.modifiers.remove(obj.modifiers["Displace"])
    bpy.context.view_layer.update()
    assert live.status(obj) == ""
    other = arm.copy()
    other.data = arm.data.copy()
    bpy.context.scene.collection.objects.link(other)
    obj.modifiers[obj.skinkit.armature_modifier].object = other
    bpy.context.view_layer.update()
    assert live.status(obj).startswith("Armature modifier 'Armature' of 'Body' now uses"), \
        live.status(obj)
    np.testing.assert_array_equal(harness.evaluated_positions(obj), harness.rest_positions(obj))


def test_duplicates_get_their_own_carrier():
    obj, arm = humanoid()
    assert harness.bind(obj) == {'FINISHED'}
    harness.select_only(obj)
    bpy.ops.object.duplicate()
    copy = bpy.context.view_layer.objects.active
    assert copy != obj and copy.skinkit.bound
    copy.location.x += 2.0
    pose_randomly(arm, 13)
    assert copy.skinkit.carrier != obj.skinkit.carrier
    assert live.status(copy) == "" and live.status(obj) == ""
    np.testing.assert_allclose(harness.evaluated_positions(copy), harness.armature_modifier_now(copy),
                               atol=1e-5)
    np.testing.assert_allclose(harness.evaluated_positions(obj), harness.armature_modifier_now(obj),
                               atol=1e-5)


def test_unbind_removes_exactly_what_skinkit_made():
    obj, arm = humanoid()
    before = mesh_state(obj.data)
    stack_before = [(m.name, m.type, m.show_viewport, m.show_render) for m in obj.modifiers]
    arm_mod = next(m for m in obj.modifiers if m.type == 'ARMATURE')
    settings = (arm_mod.use_vertex_groups, arm_mod.use_bone_envelopes)
    objects, meshes, groups = (set(bpy.data.objects), set(bpy.data.meshes),
                               set(bpy.data.node_groups))
    assert harness.bind(obj) == {'FINISHED'}
    pose_randomly(arm, 14)
    assert bpy.ops.skinkit.unbind() == {'FINISHED'}
    assert [(m.name, m.type, m.show_viewport, m.show_render) for m in obj.modifiers] == stack_before
    assert (arm_mod.use_vertex_groups, arm_mod.use_bone_envelopes) == settings
    assert set(bpy.data.objects) == objects and set(bpy.data.meshes) == meshes
    assert set(bpy.data.node_groups) == groups
    assert mesh_state(obj.data) == before


def test_appending_a_bound_character_into_a_file_that_has_one():
    obj, arm = humanoid()
    assert harness.bind(obj) == {'FINISHED'}
    library = harness.temp_blend("character")
    bpy.ops.wm.save_as_mainfile(filepath=library)
    obj, arm = humanoid()  # the shot file, with its own bound character
    assert harness.bind(obj) == {'FINISHED'}
    with bpy.data.libraries.load(library, link=False) as (src, dst):
        dst.objects = [n for n in src.objects if n in ("Body", arm.name)]
    appended = [o for o in dst.objects if o is not None]
    for o in appended:
        bpy.context.scene.collection.objects.link(o)
    body = next(o for o in appended if o.type == 'MESH')
    assert body != obj and body.skinkit.bound
    assert stack.deformer_modifier(body).node_group.name != stack.deformer_modifier(obj).node_group.name
    pose_randomly(arm, 15)
    pose_randomly(next(o for o in appended if o.type == 'ARMATURE'), 16)
    for o in (obj, body):
        assert live.status(o) == "", live.status(o)
        np.testing.assert_allclose(harness.evaluated_positions(o), harness.armature_modifier_now(o),
                                   atol=1e-5)
    harness.select_only(body)
    assert bpy.ops.skinkit.rebind() == {'FINISHED'}
    assert sum(1 for m in body.modifiers if stack.deformer_modifier(body) == m) == 1
    assert len([m for m in body.modifiers if m.type == 'NODES']) == 1
    assert bpy.ops.skinkit.unbind() == {'FINISHED'}
    assert len(body.data.vertices) and np.ptp(harness.evaluated_positions(body), axis=0).min() > 0


def test_two_scenes_sharing_a_bound_mesh_settle():
    obj, arm = humanoid()
    assert harness.bind(obj) == {'FINISHED'}
    other = bpy.data.scenes.new("Other")
    other.collection.objects.link(obj)
    other.collection.objects.link(arm)
    other.frame_set(40)
    writes = []
    carrier_mesh = obj.skinkit.carrier.data

    def count(scene, depsgraph=None):
        if any(getattr(u.id, "original", u.id) == carrier_mesh for u in
               (depsgraph or bpy.context.evaluated_depsgraph_get()).updates):
            writes.append(scene.name)
    bpy.app.handlers.depsgraph_update_post.append(count)
    try:
        pose_randomly(arm, 17)
        for _ in range(5):
            bpy.context.view_layer.update()
    finally:
        bpy.app.handlers.depsgraph_update_post.remove(count)
    assert len(writes) <= 2, writes


def test_save_and_reload_restore_the_live_result_exactly():
    obj, arm = humanoid()
    mirror = obj.modifiers.new("Mirror", 'MIRROR')
    mirror.use_mirror_vertex_groups = True
    move_first(obj, "Mirror")
    assert harness.bind(obj) == {'FINISHED'}
    pose_randomly(arm, 18)
    harness.assert_exact_round_trip(obj)


if __name__ == "__main__":
    harness.run(globals())
