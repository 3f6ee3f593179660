# SPDX-License-Identifier: GPL-3.0-or-later
"""Pose-space correctives: add, sculpt, apply, edit, mirror and remove them,
and their panel (ui.py). The stored shapes are read by data/correctives.py,
which the live deformer applies before skinning."""

from . import ui

register, unregister = ui.register, ui.unregister
