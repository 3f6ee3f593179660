# SPDX-License-Identifier: GPL-3.0-or-later
"""Everything of SkinKit that uses bpy."""

from . import handlers, operators, panel, props

_MODULES = (props, operators, panel, handlers)


def register():
    for module in _MODULES:
        module.register()


def unregister():
    for module in reversed(_MODULES):
        module.unregister()
