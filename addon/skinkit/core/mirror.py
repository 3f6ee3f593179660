# SPDX-License-Identifier: GPL-3.0-or-later
"""The X-mirror rule shared by automatic weights and correctives: bone names
(.L/.R, _L/_R, Left/Right) and vertex partners across local X."""

import re

import numpy as np


def mirror_name(name):
    """The bone name on the other side (.L/.R, _L/_R, Left/Right), or name."""
    for a, b in ((r"([._ -])L$", r"\1R"), (r"([._ -])R$", r"\1L"), (r"([._ -])l$", r"\1r"),
                 (r"([._ -])r$", r"\1l"), (r"Left", "Right"), (r"Right", "Left")):
        if re.search(a, name):
            return re.sub(a, b, name, count=1)
    return name


def mirror_partners(positions):
    """For each of the (V,3) positions, the index of the vertex at its
    position mirrored across local X (within 1e-4 of the mesh size), or -1."""
    positions = np.asarray(positions, dtype=np.float64)
    diag = float(np.linalg.norm(positions.max(0) - positions.min(0))) or 1.0
    key = np.round(positions / (1e-4 * diag)).astype(np.int64)
    lookup = {tuple(k): i for i, k in enumerate(key)}
    flipped = key.copy()
    flipped[:, 0] = -flipped[:, 0]
    return np.array([lookup.get(tuple(k), -1) for k in flipped], dtype=np.int64)
