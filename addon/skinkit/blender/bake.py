# SPDX-License-Identifier: GPL-3.0-or-later
"""Batch deformation over a frame range without the modifier stack: per frame
only transforms and armatures are evaluated (the mesh's modifiers are muted), bone
matrices are gathered, and the native skin deforms with each method asked for.
"""

import contextlib

import bpy
import numpy as np

from . import binding
from .source import BindError, DeformSource, dqs_scale_mode


def bake_source(obj, depsgraph=None):
    """The DeformSource to bake obj: from its binding if bound, otherwise from
    its Armature modifier as skinkit.bind would take it, changing nothing."""
    s = obj.skinkit
    if not s.bound:
        return binding.plan(obj).source
    if s.armature is None:
        raise BindError("The armature of '%s' is missing" % obj.name)
    return DeformSource(obj, s.armature, [b.name for b in s.bones], s.max_influences,
                        depsgraph or bpy.context.evaluated_depsgraph_get(), fast_read=True,
                        smooth_pruning=s.smooth_pruning)


@contextlib.contextmanager
def modifiers_muted(objects):
    """Turns off the viewport modifiers of objects (and SkinKit's live updates)
    so that frame_set evaluates transforms and armatures but no deformation;
    restores everything afterwards. (Hiding the objects instead would leave
    their matrix_world stale when a parent moves.)"""
    from . import runtime
    saved = [(m, m.show_viewport) for o in objects for m in o.modifiers]
    suspended = runtime.suspended
    try:
        runtime.suspended = True
        for m, _ in saved:
            m.show_viewport = False
        yield
    finally:
        for m, shown in saved:
            m.show_viewport = shown
        runtime.suspended = suspended


def deform_frames(sources, frames, methods):
    """Yields (frame, {(object name, method): (V,3) float32 positions}) for each
    frame, evaluating only the armatures. The arrays are reused between frames:
    copy what must outlive the iteration."""
    scene = bpy.context.scene
    outputs = {(src.obj.name, m): np.empty((src.num_vertices, 3), dtype=np.float32)
               for src in sources for m in methods}
    for src in sources:
        for m in methods:
            src.prepare(m, src.obj.skinkit.blend_group)
    with modifiers_muted([src.obj for src in sources]):
        for frame in frames:
            scene.frame_set(frame)
            depsgraph = bpy.context.evaluated_depsgraph_get()
            for src in sources:
                inputs = src.frame_inputs(depsgraph)
                mode = dqs_scale_mode(src.obj.skinkit)
                for m in methods:
                    src.deform(m, inputs, outputs[(src.obj.name, m)], dqs_scale=mode)
            yield frame, outputs


def export_alembic(objects, filepath, frame_start, frame_end):
    """Exports objects over the frame range through Blender's Alembic exporter,
    which evaluates each frame with SkinKit's live deformer in the stack.
    Raises BindError when this Blender has no Alembic support."""
    from . import compat
    if not compat.has_alembic():
        raise BindError("This Blender (%s) is built without Alembic; bake to PC2 instead"
                        % bpy.app.version_string)
    view_layer = bpy.context.view_layer
    saved_active = view_layer.objects.active
    saved_selection = [o for o in view_layer.objects if o.select_get()]
    try:
        for o in view_layer.objects:
            o.select_set(o in objects)
        if objects:
            view_layer.objects.active = objects[0]
        result = bpy.ops.wm.alembic_export(filepath=filepath, start=frame_start, end=frame_end,
                                           selected=True, as_background_job=False)
    finally:
        for o in view_layer.objects:
            o.select_set(o in saved_selection)
        view_layer.objects.active = saved_active
    if result != {'FINISHED'}:
        raise BindError("Alembic export to '%s' failed" % filepath)
