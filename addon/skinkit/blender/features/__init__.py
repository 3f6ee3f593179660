# SPDX-License-Identifier: GPL-3.0-or-later
"""What SkinKit offers beyond the live deformer, one package each. A feature
imports the deformer and the data layer, never the UI layer or another
feature, and plugs into frames through deformer.hooks."""

from . import auto_weights, bake, compare, correctives, ik

FEATURES = (compare, ik, correctives, auto_weights, bake)


def register():
    for feature in FEATURES:
        feature.register()


def unregister():
    for feature in reversed(FEATURES):
        feature.unregister()
