# SPDX-License-Identifier: GPL-3.0-or-later
"""Automatic weights: robust heat diffusion written as vertex groups
(auto_weights.py) and its operator (ui.py)."""

from . import ui

register, unregister = ui.register, ui.unregister
