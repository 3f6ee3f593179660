# SPDX-License-Identifier: GPL-3.0-or-later
"""Undo and redo, through Blender's real undo stack, across Bind, Unbind,
Rebind, automatic weights and corrective edits: undo gives back exactly the
state before (rest mesh, weights, modifier stack, SkinKit's settings, what the
viewport shows), redo exactly the state after, and the live deformer keeps
working on either side."""

import os
import sys

import bpy
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
import harness  # noqa: E402

from skinkit.blender.deformer import live  # noqa: E402


def as_a_click(operator, **props):
    """Runs an operator as a click in the UI does: one undo step after it.
    (A plain bpy.ops call from a script pushes none.)"""
    result = operator('EXEC_DEFAULT', True, **props)
    assert result == {'FINISHED'}, result
    return result


def undo_redo_check(name, change, setup=None, steps=1):
    """snapshot, change() (pushing `steps` undo steps), snapshot; undo that
    many steps: the first snapshot again; redo: the second. Returns the
    object after the redo."""
    bpy.ops.ed.undo_push(message="SkinKit test: before")
    before = harness.snapshot(bpy.data.objects[name])
    change()
    after = harness.snapshot(bpy.data.objects[name])
    assert any(not _same(after[k], before[k]) for k in before), "the change changed nothing"
    for _ in range(steps):
        assert bpy.ops.ed.undo() == {'FINISHED'}
    harness.assert_same_snapshot(harness.snapshot(bpy.data.objects[name]), before, "after undo")
    for _ in range(steps):
        assert bpy.ops.ed.redo() == {'FINISHED'}
    harness.assert_same_snapshot(harness.snapshot(bpy.data.objects[name]), after, "after redo")
    return bpy.data.objects[name]


def _same(a, b):
    if isinstance(b, np.ndarray):
        return a.shape == b.shape and np.array_equal(a, b)
    return a == b


def assert_live(obj):
    """The deformer still follows the frame: the Armature modifier's shape
    with Preserve Volume for DQS."""
    scene = bpy.context.scene
    for frame in (7, 20):
        scene.frame_set(frame)
        assert live.status(obj) == "", live.status(obj)
        truth = harness.armature_modifier_now(obj)
        np.testing.assert_allclose(harness.evaluated_positions(obj), truth, atol=1e-5)


def open_tube(frame=20):
    harness.open_fixture("01_bend_tube")
    bpy.context.scene.frame_set(frame)
    obj = bpy.data.objects["Tube"]
    harness.select_only(obj)
    return obj


def test_undo_and_redo_bind():
    open_tube()
    obj = undo_redo_check("Tube", lambda: as_a_click(bpy.ops.skinkit.bind))
    assert obj.skinkit.bound
    assert_live(obj)
    assert bpy.ops.ed.undo() == {'FINISHED'}  # and back to unbound: Blender's own modifier shows
    obj = bpy.data.objects["Tube"]
    assert not obj.skinkit.bound
    arm_mod = next(m for m in obj.modifiers if m.type == 'ARMATURE')
    assert arm_mod.show_viewport and len(obj.modifiers) == 1


def test_undo_and_redo_unbind():
    obj = open_tube()
    harness.bind(obj)
    obj.skinkit.method = 'DQS'
    obj = undo_redo_check("Tube", lambda: as_a_click(bpy.ops.skinkit.unbind))
    assert not obj.skinkit.bound
    assert bpy.ops.ed.undo() == {'FINISHED'}
    obj = bpy.data.objects["Tube"]
    assert obj.skinkit.bound and obj.skinkit.method == 'DQS'
    assert_live(obj)


def test_undo_and_redo_rebind_after_a_topology_change():
    import bmesh
    obj = open_tube()
    harness.bind(obj)
    harness.edit_mesh(obj, lambda bm: bmesh.ops.delete(bm, geom=[bm.verts[0]], context='VERTS'))
    harness.assert_status(obj, "The mesh topology of 'Tube' changed after binding (bound to 514 "
                               "vertices, it has 513 now). Press Rebind to bind the new mesh, or "
                               "undo the edit.")
    obj = undo_redo_check("Tube", lambda: as_a_click(bpy.ops.skinkit.rebind))
    assert_live(obj)


def test_undo_and_redo_automatic_weights():
    obj = open_tube(frame=1)
    harness.bind(obj)
    before = harness.vertex_weights(obj)
    obj = undo_redo_check("Tube", lambda: as_a_click(bpy.ops.skinkit.auto_weights))
    assert harness.vertex_weights(obj) != before
    assert_live(obj)


def sculpted_target(obj):
    posed = harness.evaluated_positions(obj)
    goal = posed * np.array([1.05, 1.05, 1.0])
    mesh = bpy.data.meshes.new("Sculpt")
    mesh.vertices.add(len(goal))
    mesh.vertices.foreach_set("co", goal.astype(np.float32).reshape(-1))
    target = bpy.data.objects.new("Sculpt", mesh)
    bpy.context.scene.collection.objects.link(target)
    target.matrix_world = obj.matrix_world.copy()
    return target


def test_undo_and_redo_corrective_add_sculpt_apply_and_remove():
    obj = open_tube(frame=24)
    harness.bind(obj)
    target = sculpted_target(obj)
    harness.select_only(obj)
    obj = undo_redo_check("Tube", lambda: as_a_click(bpy.ops.skinkit.add_corrective,
                                                      target_object=target.name, name="Elbow"))
    assert [c.name for c in obj.skinkit.correctives] == ["Elbow"]

    def sculpt_and_apply():
        harness.select_only(bpy.data.objects["Tube"])
        as_a_click(bpy.ops.skinkit.corrective_sculpt)
        copy = bpy.data.objects["Tube"].skinkit.corrective_sculpt
        co = np.empty(len(copy.data.vertices) * 3, dtype=np.float32)
        copy.data.vertices.foreach_get("co", co)
        copy.data.vertices.foreach_set("co", co + np.float32(0.01))
        copy.data.update()
        bpy.ops.ed.undo_push(message="SkinKit test: sculpt")
        as_a_click(bpy.ops.skinkit.corrective_apply)
    obj = undo_redo_check("Tube", sculpt_and_apply, steps=3)
    assert obj.skinkit.corrective_sculpt is None and len(obj.skinkit.correctives) == 2
    names = [c.name for c in obj.skinkit.correctives]

    harness.select_only(obj)
    obj.skinkit.corrective_active = 0
    obj = undo_redo_check("Tube", lambda: as_a_click(bpy.ops.skinkit.corrective_remove))
    assert [c.name for c in obj.skinkit.correctives] == names[1:]
    assert bpy.ops.ed.undo() == {'FINISHED'}
    obj = bpy.data.objects["Tube"]
    assert [c.name for c in obj.skinkit.correctives] == names


harness.run(globals())
