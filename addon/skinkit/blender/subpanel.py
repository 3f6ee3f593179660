# SPDX-License-Identifier: GPL-3.0-or-later
"""What the features' sub-panels of the SkinKit panel share (below the
features, so each can use it without importing the UI layer)."""


class SkinKitSubPanel:
    """Mixin of a sub-panel of the SkinKit panel in the Modifier tab: closed
    until opened, shown on bound meshes (override poll for others)."""
    bl_space_type = 'PROPERTIES'
    bl_region_type = 'WINDOW'
    bl_context = "modifier"
    bl_parent_id = "SKINKIT_PT_skinning"
    bl_options = {'DEFAULT_CLOSED'}

    @classmethod
    def poll(cls, context):
        obj = context.object
        return obj is not None and obj.type == 'MESH' and obj.skinkit.bound
