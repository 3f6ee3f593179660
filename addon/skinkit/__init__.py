# SPDX-License-Identifier: GPL-3.0-or-later
"""SkinKit: LBS and dual quaternion skinning for Blender, from a native library.

This file only registers. skinkit.core (numpy, no bpy) and skinkit.native
import without Blender; skinkit.blender holds everything that uses bpy.
"""

bl_info = {
    "name": "SkinKit",
    "author": "SkinKit developers",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "Properties > Modifiers > SkinKit",
    "description": "Linear blend and dual quaternion skinning from a native library, live in "
                   "the modifier stack",
    "category": "Rigging",
}


def register():
    from . import blender  # not at the top: skinkit.core must import without bpy
    blender.register()


def unregister():
    from . import blender  # not at the top: skinkit.core must import without bpy
    blender.unregister()
