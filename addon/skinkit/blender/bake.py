# SPDX-License-Identifier: GPL-3.0-or-later
"""Batch deformation over a frame range without the modifier stack: per frame
only transforms and armatures are evaluated (the mesh's modifiers are muted), bone
matrices are gathered, and the native skin deforms with each method asked for.
"""

import contextlib

import bpy
import numpy as np

from . import binding
from .shape_keys import ShapeKeyRest


class BakeSource:
    """What one object needs for baking: its native skin and bone lookup.
    Built from the current binding if bound, otherwise from its Armature
    modifier (as skinkit.bind would), without changing the object."""

    def __init__(self, obj):
        s = obj.skinkit
        if s.bound:
            if s.armature is None:
                raise binding.BindError("The armature of '%s' is missing" % obj.name)
            self.armature = s.armature
            self.bone_names = [b.name for b in s.bones]
            max_influences = s.max_influences
        else:
            mod, self.bone_names = binding.plan(obj)
            self.armature = mod.object
            max_influences = s.max_influences
        self.obj = obj
        self.skin = binding.build_skin(obj, self.armature, self.bone_names, max_influences)
        index = {pb.name: i for i, pb in enumerate(self.armature.pose.bones)}
        missing = [n for n in self.bone_names if n not in index]
        if missing:
            raise binding.BindError("Bone '%s' is missing from armature '%s'"
                                    % (missing[0], self.armature.name))
        self.pose_index = np.array([index[n] for n in self.bone_names], dtype=np.intp)
        self.pose_buffer = np.empty(len(self.armature.pose.bones) * 16, dtype=np.float32)
        shape = ShapeKeyRest(obj)
        self.shape = shape if shape.present and shape.supported else None

    def frame_inputs(self, depsgraph):
        """(pose (B,4,4), object_to_armature (4,4), armature_to_object (4,4),
        rest (V,3) after shape keys or None) now."""
        arm_eval = self.armature.evaluated_get(depsgraph)
        obj_eval = self.obj.evaluated_get(depsgraph)
        arm_eval.pose.bones.foreach_get("matrix", self.pose_buffer)
        pose = self.pose_buffer.reshape(-1, 4, 4).transpose(0, 2, 1)[self.pose_index]
        to_arm = (np.array(arm_eval.matrix_world.inverted_safe(), dtype=np.float64)
                  @ np.array(obj_eval.matrix_world, dtype=np.float64))
        rest = self.shape.rest(self.shape.state(self.obj)) if self.shape is not None else None
        return pose, to_arm, np.linalg.inv(to_arm), rest

    def close(self):
        self.skin.close()


@contextlib.contextmanager
def modifiers_muted(objects):
    """Turns off the viewport modifiers of objects (and SkinKit's live updates)
    so that frame_set evaluates transforms and armatures but no deformation;
    restores everything afterwards. (Hiding the objects instead would leave
    their matrix_world stale when a parent moves.)"""
    from . import runtime
    saved = [(m, m.show_viewport) for o in objects for m in o.modifiers]
    try:
        runtime.suspended = True
        for m, _ in saved:
            m.show_viewport = False
        yield
    finally:
        for m, shown in saved:
            m.show_viewport = shown
        runtime.suspended = False


def deform_frames(sources, frames, methods):
    """Yields (frame, {(object name, method): (V,3) float32 positions}) for each
    frame, evaluating only the armatures. The arrays are reused between frames:
    copy what must outlive the iteration."""
    scene = bpy.context.scene
    outputs = {(src.obj.name, m): np.empty((src.skin.num_vertices, 3), dtype=np.float32)
               for src in sources for m in methods}
    with modifiers_muted([src.obj for src in sources]):
        for frame in frames:
            scene.frame_set(frame)
            depsgraph = bpy.context.evaluated_depsgraph_get()
            for src in sources:
                pose, to_arm, from_arm, rest = src.frame_inputs(depsgraph)
                for m in methods:
                    src.skin.deform(m, pose, to_arm, from_arm, out=outputs[(src.obj.name, m)],
                                    rest_positions=rest)
            yield frame, outputs
