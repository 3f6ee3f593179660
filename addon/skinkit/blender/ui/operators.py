# SPDX-License-Identifier: GPL-3.0-or-later
"""skinkit.bind, skinkit.unbind, skinkit.rebind: on the active mesh and every
other selected mesh (a character is often several meshes on one armature)."""

import bpy

from ..deformer import binding, live
from ..errors import UserError


def _targets(context, bound):
    """The active mesh and the selected meshes whose binding state is `bound`,
    active first."""
    objects = []
    active = context.object
    if active is not None:
        objects.append(active)
    objects += [o for o in getattr(context, "selected_objects", []) if o != active]
    return [o for o in objects if o.type == 'MESH' and o.skinkit.bound == bound]


def _report_all(op, done, failed, verb):
    """One report for many objects: errors first, then a summary."""
    for obj, message in failed:
        op.report({'ERROR'}, message if len(failed) + len(done) == 1 else "%s: %s" % (obj.name, message))
    if done:
        notes = [n for obj in done for n in binding.limitations(obj)]
        messages = [live.status(obj) for obj in done if live.status(obj)]
        names = ", ".join("'%s'" % o.name for o in done)
        if messages or notes:
            op.report({'WARNING'}, "%s %s, but %s" % (verb, names, "; ".join(messages + notes)))
        else:
            op.report({'INFO'}, "%s %s" % (verb, names))
    return {'FINISHED'} if done else {'CANCELLED'}


class SKINKIT_OT_bind(bpy.types.Operator):
    """Bind the mesh (and the other selected meshes) to the armature of its Armature modifier, and deform it with SkinKit"""
    bl_idname = "skinkit.bind"
    bl_label = "Bind"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        return bool(_targets(context, bound=False))

    def execute(self, context):
        done, failed = [], []
        for obj in _targets(context, bound=False):
            try:
                planned = binding.bind(obj)
            except UserError as e:
                failed.append((obj, str(e)))
                continue
            live.adopt(obj, planned.skin)
            done.append(obj)
        return _report_all(self, done, failed, "Bound")


class SKINKIT_OT_unbind(bpy.types.Operator):
    """Remove SkinKit's deformer and restore the Armature modifier as it was"""
    bl_idname = "skinkit.unbind"
    bl_label = "Unbind"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        return bool(_targets(context, bound=True))

    def execute(self, context):
        done = _targets(context, bound=True)
        for obj in done:
            live.forget(obj)
            for note in binding.unbind(obj):
                self.report({'WARNING'}, "'%s': %s" % (obj.name, note))
            obj.data.update_tag()
        return _report_all(self, done, [], "Unbound")


class SKINKIT_OT_rebind(bpy.types.Operator):
    """Bind again from the current mesh, vertex groups and bones (after editing them)"""
    bl_idname = "skinkit.rebind"
    bl_label = "Rebind"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        return bool(_targets(context, bound=True))

    def execute(self, context):
        done, failed = [], []
        for obj in _targets(context, bound=True):
            method, comparing = obj.skinkit.method, obj.skinkit.compare
            try:
                planned = binding.plan(obj, rebinding=True)
            except UserError as e:
                failed.append((obj, str(e)))  # the old binding stays as it was
                continue
            live.forget(obj)
            binding.unbind(obj)
            binding.bind(obj, planned)
            live.adopt(obj, planned.skin)  # before the method: its update would build one
            obj.skinkit.method = method
            obj.skinkit.compare = comparing
            done.append(obj)
        return _report_all(self, done, failed, "Rebound")


CLASSES = (SKINKIT_OT_bind, SKINKIT_OT_unbind, SKINKIT_OT_rebind)

register, unregister = bpy.utils.register_classes_factory(CLASSES)
