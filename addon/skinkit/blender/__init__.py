# SPDX-License-Identifier: GPL-3.0-or-later
"""Everything of SkinKit that uses bpy."""

from . import compare, corrective_ops, handlers, operators, panel, props

_MODULES = (props, operators, corrective_ops, panel, handlers, compare)


def register():
    for module in _MODULES:
        module.register()


def unregister():
    for module in reversed(_MODULES):
        module.unregister()
