# SPDX-License-Identifier: GPL-3.0-or-later
"""Readers and writers of Blender data: the mesh, its vertex groups and shape
keys, the armature's bones, the stored correctives, SkinKit's place in the
modifier stack. Nothing here knows about the live deformer or the features."""
