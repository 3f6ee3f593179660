# SPDX-License-Identifier: GPL-3.0-or-later
"""skinkit.bind, skinkit.unbind, skinkit.rebind."""

import bpy

from . import binding, runtime
from .binding import BindError


def _active_mesh(context):
    obj = context.object
    return obj if obj is not None and obj.type == 'MESH' else None


class _OnBoundMesh:
    @classmethod
    def poll(cls, context):
        obj = _active_mesh(context)
        return obj is not None and obj.skinkit.bound


class SKINKIT_OT_bind(bpy.types.Operator):
    """Bind the mesh to the armature of its Armature modifier, and deform it with SkinKit"""
    bl_idname = "skinkit.bind"
    bl_label = "Bind"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        obj = _active_mesh(context)
        return obj is not None and not obj.skinkit.bound

    def execute(self, context):
        obj = context.object
        try:
            names = binding.bind(obj)
        except BindError as e:
            self.report({'ERROR'}, str(e))
            return {'CANCELLED'}
        runtime.forget(obj)
        runtime.request_update(obj)
        message = runtime.status(obj)
        notes = binding.limitations(obj)
        if message:
            self.report({'WARNING'}, message)
        elif notes:
            self.report({'WARNING'}, "Bound '%s', but %s" % (obj.name, "; ".join(notes)))
        else:
            self.report({'INFO'}, "Bound '%s' to %d bones of '%s'"
                        % (obj.name, len(names), obj.skinkit.armature.name))
        return {'FINISHED'}


class SKINKIT_OT_unbind(_OnBoundMesh, bpy.types.Operator):
    """Remove SkinKit's deformer and restore the Armature modifier as it was"""
    bl_idname = "skinkit.unbind"
    bl_label = "Unbind"
    bl_options = {'REGISTER', 'UNDO'}

    def execute(self, context):
        obj = context.object
        runtime.forget(obj)
        binding.unbind(obj)
        obj.data.update_tag()
        self.report({'INFO'}, "Unbound '%s'" % obj.name)
        return {'FINISHED'}


class SKINKIT_OT_rebind(_OnBoundMesh, bpy.types.Operator):
    """Bind again from the current mesh, vertex groups and bones (after editing them)"""
    bl_idname = "skinkit.rebind"
    bl_label = "Rebind"
    bl_options = {'REGISTER', 'UNDO'}

    def execute(self, context):
        obj = context.object
        method = obj.skinkit.method
        try:
            binding.plan(obj, rebinding=True)
        except BindError as e:
            self.report({'ERROR'}, str(e))
            return {'CANCELLED'}  # the old binding stays as it was
        runtime.forget(obj)
        binding.unbind(obj)
        binding.bind(obj)
        obj.skinkit.method = method
        runtime.request_update(obj)
        self.report({'INFO'}, "Rebound '%s'" % obj.name)
        return {'FINISHED'}


CLASSES = (SKINKIT_OT_bind, SKINKIT_OT_unbind, SKINKIT_OT_rebind)


register, unregister = bpy.utils.register_classes_factory(CLASSES)
