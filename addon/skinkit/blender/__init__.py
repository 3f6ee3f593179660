# SPDX-License-Identifier: GPL-3.0-or-later
"""Everything of SkinKit that uses bpy, in layers whose imports point one way:

    ui -> features -> deformer -> data -> compat, errors -> skinkit.core -> skinkit.native

docs/ARCHITECTURE.md says what each layer holds and where a change goes.
"""

from . import features, ui
from .deformer import handlers


def register():
    ui.register_properties()  # first: everything else reads Object.skinkit
    handlers.register()
    ui.register()             # the SkinKit panel before the features' sub-panels
    features.register()


def unregister():
    features.unregister()
    ui.unregister()
    handlers.unregister()
    ui.unregister_properties()
