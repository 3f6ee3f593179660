# SPDX-License-Identifier: GPL-3.0-or-later
"""What the user sees of the binding itself: Object.skinkit's settings
(props.py), the SkinKit panel (panel.py) and Bind, Unbind, Rebind
(operators.py). The features' panels and operators live with each feature."""

from . import operators, panel, props

register_properties, unregister_properties = props.register, props.unregister


def register():
    operators.register()
    panel.register()


def unregister():
    panel.unregister()
    operators.unregister()
