# SPDX-License-Identifier: GPL-3.0-or-later
"""IK chains: analytic two-bone IK solved live before the skinning and baked
to sparse FK keys (chains.py), the panel and operators (ui.py)."""

from ...deformer import hooks
from . import chains, ui


def register():
    ui.register()
    hooks.plug(hooks.pose_solvers, chains.update_scene)
    hooks.plug(hooks.resets, chains.forget_all)


def unregister():
    hooks.unplug(hooks.resets, chains.forget_all)
    hooks.unplug(hooks.pose_solvers, chains.update_scene)
    ui.unregister()
