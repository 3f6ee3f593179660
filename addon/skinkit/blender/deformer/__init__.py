# SPDX-License-Identifier: GPL-3.0-or-later
"""The live deformer: binding a mesh (binding.py), its native skin and
per-frame inputs (mesh_skin.py), the per-object cache and update (live.py),
Blender's app handlers that run it (handlers.py), and the hooks through which
features take part in a frame (hooks.py)."""
