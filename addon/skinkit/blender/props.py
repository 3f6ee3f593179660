# SPDX-License-Identifier: GPL-3.0-or-later
"""Per-object settings, saved with the .blend: Object.skinkit."""

import bpy
from bpy.props import (BoolProperty, CollectionProperty, EnumProperty, IntProperty,
                       PointerProperty, StringProperty)

METHOD_ITEMS = [
    ('LBS', "Linear Blend", "Linear blend skinning, as the Armature modifier without "
            "Preserve Volume"),
    ('DQS', "Dual Quaternion", "Dual quaternion skinning: keeps volume at twisting joints, as "
            "the Armature modifier's Preserve Volume"),
]


def _method_changed(self, context):
    from . import runtime
    runtime.request_update(self.id_data)


def _is_armature(self, obj):
    return obj.type == 'ARMATURE'


class SkinKitBone(bpy.types.PropertyGroup):
    """One bound bone; `name` (from PropertyGroup) is the bone and vertex group name."""


class SkinKitSettings(bpy.types.PropertyGroup):
    method: EnumProperty(name="Method", items=METHOD_ITEMS, default='LBS',
                         description="Skinning method, switchable live",
                         update=_method_changed)
    max_influences: IntProperty(
        name="Max Influences", default=0, min=0, max=64,
        description="Keep only this many heaviest influences per vertex (0 keeps all, as the "
                    "Armature modifier does; each B-Bone segment joint counts as one). Takes "
                    "effect at the next bind")

    # Binding state, written by skinkit.bind and cleared by skinkit.unbind.
    bound: BoolProperty(name="Bound", default=False, options={'HIDDEN'})
    armature: PointerProperty(name="Armature", type=bpy.types.Object, poll=_is_armature,
                              options={'HIDDEN'})
    bones: CollectionProperty(type=SkinKitBone, options={'HIDDEN'})
    armature_modifier: StringProperty(options={'HIDDEN'})
    deformer_modifier: StringProperty(options={'HIDDEN'})
    saved_show_viewport: BoolProperty(options={'HIDDEN'})
    saved_show_render: BoolProperty(options={'HIDDEN'})
    vertex_count: IntProperty(options={'HIDDEN'})
    topology: StringProperty(options={'HIDDEN'},
                             description="Hash of the mesh topology at bind time")


CLASSES = (SkinKitBone, SkinKitSettings)


_register_classes, _unregister_classes = bpy.utils.register_classes_factory(CLASSES)


def register():
    _register_classes()
    bpy.types.Object.skinkit = PointerProperty(type=SkinKitSettings)


def unregister():
    del bpy.types.Object.skinkit
    _unregister_classes()
