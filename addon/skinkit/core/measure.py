# SPDX-License-Identifier: GPL-3.0-or-later
"""Figures for comparing deformations: enclosed volume, displacement."""

import numpy as np

from .arrays import as_float32, as_int32


def is_closed(triangles):
    """True when every edge of the (T,3) triangles is shared by exactly two
    triangles with opposite orientation, so the enclosed volume is defined."""
    t = as_int32(triangles, "triangles", (None, 3)).astype(np.int64)
    if len(t) == 0:
        return False
    directed = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
    n = int(t.max()) + 1
    forward = directed[:, 0] * n + directed[:, 1]
    backward = directed[:, 1] * n + directed[:, 0]
    uniq, counts = np.unique(forward, return_counts=True)
    if np.any(counts != 1):
        return False
    return bool(np.all(np.isin(backward, uniq)))


def volume(positions, triangles):
    """Signed volume enclosed by (T,3) triangles over (V,3) positions
    (divergence theorem: sum of det[a, b, c] / 6), in float64."""
    p = as_float32(positions, "positions", (None, 3)).astype(np.float64)
    t = as_int32(triangles, "triangles", (None, 3))
    a, b, c = p[t[:, 0]], p[t[:, 1]], p[t[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def displacement(a, b):
    """Per-vertex distance between two (V,3) position arrays, float64."""
    a = as_float32(a, "a", (None, 3)).astype(np.float64)
    b = as_float32(b, "b", (a.shape[0], 3)).astype(np.float64)
    return np.linalg.norm(a - b, axis=1)
