# SPDX-License-Identifier: GPL-3.0-or-later
"""Application handlers: when the live deformer runs.

- frame_change_post: scrubbing, playback, frame_set in scripts and bakes;
- depsgraph_update_post: posing bones, moving the armature or the mesh,
  changing settings; SkinKit's own attribute write also lands here, and is
  skipped because the pose it was computed from has not changed;
- load_post, undo_post, redo_post: forget caches (they hold nothing that is
  not rebuilt from the file) and deform the bound objects once.
"""

import traceback

import bpy
from bpy.app.handlers import persistent

from ..data import updates
from . import hooks, live

_busy = False


def _run(scene, depsgraph, structure, fast_read=False, may_evaluate=False):
    global _busy
    if _busy:
        return  # never re-enter (an update triggered by our own update)
    _busy = True
    try:
        # Pose solvers (IK) first: they pose the bones that the skinning then
        # reads. The depsgraph cannot evaluate the new pose from inside its own
        # handler, so the solved pose matrices are handed to the skinning.
        solved = {}
        for solve in hooks.pose_solvers:
            try:
                solved.update(solve(scene))
            except Exception:  # a handler must never raise into Blender
                traceback.print_exc()
        live.update_scene(scene, depsgraph, structure, fast_read, solved, may_evaluate)
        if not bpy.app.background and live.take_pending_evaluation() and \
                not bpy.app.timers.is_registered(_evaluate_pending):
            # What needs evaluating the modifiers before the Armature modifier
            # is read right after this handler, outside the evaluation.
            bpy.app.timers.register(_evaluate_pending, first_interval=0.0)
        if solved and not bpy.app.background and not bpy.app.timers.is_registered(_reskin):
            # Blender evaluates the written pose after this handler (with the
            # constraints the Python-composed pose leaves out) without calling
            # it again: skin once more from that evaluation.
            bpy.app.timers.register(_reskin, first_interval=0.0)
    finally:
        _busy = False


def _reskin():
    scene = bpy.context.scene
    if scene is not None:
        run_now(scene)
    return None  # once


def _evaluate_pending():
    scene = bpy.context.scene
    if scene is not None:
        _run(scene, bpy.context.evaluated_depsgraph_get(), structure=True, may_evaluate=True)
    return None  # once


def run_now(scene):
    """Solves the poses and deforms every bound object of scene now (a
    setting changed); outside any evaluation."""
    _run(scene, bpy.context.evaluated_depsgraph_get(), structure=False, may_evaluate=True)


@persistent
def on_frame_change(scene, depsgraph=None):
    # A frame change moves bones; it cannot rename them or edit the rest pose.
    _run(scene, depsgraph or bpy.context.evaluated_depsgraph_get(), structure=False)


@persistent
def on_depsgraph_update(scene, depsgraph=None):
    if scene != getattr(bpy.context, "scene", scene):
        # Another scene sharing the objects: deforming for it too would have
        # the two rewrite each other's frame forever.
        return
    depsgraph = depsgraph or bpy.context.evaluated_depsgraph_get()
    structure = False
    meshes, objects = set(), set()
    for u in depsgraph.updates:
        original = getattr(u.id, "original", u.id)
        if isinstance(original, bpy.types.Armature):
            structure = True
        elif isinstance(original, bpy.types.Mesh) and u.is_updated_geometry:
            meshes.add(original.name_full)
        elif isinstance(original, bpy.types.Object) and original.type == 'MESH':
            objects.add(original.name_full)
    meshes -= updates.take_written()
    if (meshes or objects) and not updates.held():
        for obj in live.bound_objects(scene):
            # SkinKit never writes the user's mesh: an update of it is an edit.
            edited = obj.data.name_full in meshes
            if edited or obj.name_full in objects:
                live.changed(obj, edited)
    _run(scene, depsgraph, structure)


def _rebuild_all(fast_read):
    for reset in hooks.resets:
        reset()
    live.clear()
    scene = bpy.context.scene
    if scene is not None:
        _run(scene, bpy.context.evaluated_depsgraph_get(), structure=True, fast_read=fast_read,
             may_evaluate=True)


@persistent
def on_load(*_args):
    updates.release_all()  # a bake interrupted by the load never resumes
    _rebuild_all(fast_read=True)  # outside any evaluation: the fast readers are safe


@persistent
def on_undo(*_args):
    # Undo may have restored other poses: what features derived is forgotten.
    _rebuild_all(fast_read=False)  # adds no data while the undo system restores it


_HANDLERS = (
    (bpy.app.handlers.frame_change_post, on_frame_change),
    (bpy.app.handlers.depsgraph_update_post, on_depsgraph_update),
    (bpy.app.handlers.load_post, on_load),
    (bpy.app.handlers.undo_post, on_undo),
    (bpy.app.handlers.redo_post, on_undo),
)


def register():
    for handlers, fn in _HANDLERS:
        if fn not in handlers:
            handlers.append(fn)


def unregister():
    for handlers, fn in _HANDLERS:
        while fn in handlers:
            handlers.remove(fn)
    live.clear()
