# SPDX-License-Identifier: GPL-3.0-or-later
"""skinkit.auto_weights, the operator."""

import bpy

from ...errors import UserError
from . import auto_weights

class SKINKIT_OT_auto_weights(bpy.types.Operator):
    """Compute automatic weights (robust bone heat) for the deform bones and write them as vertex groups"""
    bl_idname = "skinkit.auto_weights"
    bl_label = "Automatic Weights"
    bl_options = {'REGISTER', 'UNDO'}

    max_influences: bpy.props.IntProperty(name="Max Influences", default=4, min=1, max=32,
                                          description="Bones per vertex at most")
    smoothing: bpy.props.IntProperty(name="Smoothing", default=0, min=0, max=50,
                                     description="Smoothing passes over the weights")
    only_selected: bpy.props.BoolProperty(name="Selected Bones Only", default=False,
                                          description="Weight only the selected deform bones")
    keep_locked: bpy.props.BoolProperty(name="Keep Locked Groups", default=True,
                                        description="Leave locked vertex groups as they are")
    mirror_x: bpy.props.BoolProperty(name="X Mirror", default=False,
                                     description="Make the weights symmetric across local X "
                                                 "(bones paired by .L/.R names)")

    @classmethod
    def poll(cls, context):
        obj = context.object
        return obj is not None and obj.type == 'MESH' and obj.mode in {'OBJECT', 'WEIGHT_PAINT'}

    def execute(self, context):
        objects = [context.object] + [o for o in getattr(context, "selected_objects", [])
                                      if o.type == 'MESH' and o != context.object]
        done, failed = [], []
        for obj in objects:
            try:
                report = auto_weights.run(obj, context, self.max_influences, self.smoothing,
                                          self.only_selected, self.keep_locked, self.mirror_x)
            except UserError as e:
                failed.append(str(e))
                continue
            done.append(auto_weights.describe(obj, report))
        for message in failed:
            self.report({'ERROR'}, message)
        for message in done:
            self.report({'INFO'}, message)
        return {'FINISHED'} if done else {'CANCELLED'}


CLASSES = (SKINKIT_OT_auto_weights,)

register, unregister = bpy.utils.register_classes_factory(CLASSES)
