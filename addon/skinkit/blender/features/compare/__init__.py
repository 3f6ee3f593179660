# SPDX-License-Identifier: GPL-3.0-or-later
"""Compare: a second skinning method live beside the first (compare.py), its
panel and operators (ui.py)."""

from ...deformer import hooks
from . import compare, ui


def register():
    ui.register()
    compare.register()
    hooks.plug(hooks.frame_observers, compare.FrameObserver)
    hooks.plug(hooks.on_unbind, compare.unbinding)


def unregister():
    hooks.unplug(hooks.on_unbind, compare.unbinding)
    hooks.unplug(hooks.frame_observers, compare.FrameObserver)
    compare.unregister()
    ui.unregister()
