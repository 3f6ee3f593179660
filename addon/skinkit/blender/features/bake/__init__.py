# SPDX-License-Identifier: GPL-3.0-or-later
"""Batch bakes to point caches without the modifier stack (bake.py) and the
operator (ui.py)."""

from . import ui

register, unregister = ui.register, ui.unregister
