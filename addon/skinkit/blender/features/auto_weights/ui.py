# SPDX-License-Identifier: GPL-3.0-or-later
"""skinkit.auto_weights, the operator."""

import bpy

from ... import compat
from ...errors import UserError
from . import auto_weights

class SKINKIT_OT_auto_weights(bpy.types.Operator):
    """Compute automatic weights (robust bone heat) for the deform bones and write them as vertex groups"""
    bl_idname = "skinkit.auto_weights"
    bl_label = "Automatic Weights"
    bl_options = {'REGISTER', 'UNDO'}

    max_influences: bpy.props.IntProperty(
        name="Bones per Vertex", default=4, min=1, max=32,
        description="How many bones may weight each vertex, at most (the weights written "
                    "here; the SkinKit panel's Influence Limit is applied at bind)")
    smoothing: bpy.props.IntProperty(name="Smoothing", default=0, min=0, max=50,
                                     description="Passes that smooth the weights over the "
                                                 "surface (0: none)")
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

    def invoke(self, context, event):
        # Painted weights would be replaced: confirm, with the options.
        replaced = [g.name for o in self._objects(context) for g in o.vertex_groups
                    if not (self.keep_locked and g.lock_weight)]
        if replaced:
            self._replaced = len(replaced)
            return context.window_manager.invoke_props_dialog(self, width=320)
        return self.execute(context)

    def draw(self, context):
        layout = self.layout
        if getattr(self, "_replaced", 0):
            compat.note(layout, context, "The mesh has weights: this replaces those of the "
                        "deform bones%s." % (" (locked groups are kept)" if self.keep_locked
                                             else ""), 'ERROR', box=False, width=320)
        layout.use_property_split = True
        layout.use_property_decorate = False
        col = layout.column()
        col.prop(self, "max_influences")
        col.prop(self, "smoothing")
        col.prop(self, "only_selected")
        col.prop(self, "keep_locked")
        col.prop(self, "mirror_x")

    @staticmethod
    def _objects(context):
        return [context.object] + [o for o in getattr(context, "selected_objects", [])
                                   if o.type == 'MESH' and o != context.object]

    def execute(self, context):
        objects = self._objects(context)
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
