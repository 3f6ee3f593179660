# SPDX-License-Identifier: GPL-3.0-or-later
"""Automatic skinning weights (robust bone heat), numpy in and out."""

import ctypes

import numpy as np

from .. import native
from .arrays import as_float32, as_int32

native.declare("skinkit_auto_weights", ctypes.c_int32, [
    ctypes.c_int32, ctypes.POINTER(ctypes.c_float), ctypes.c_int32, ctypes.POINTER(ctypes.c_int32),
    ctypes.c_int32, ctypes.POINTER(ctypes.c_float), ctypes.POINTER(ctypes.c_float),
    ctypes.POINTER(ctypes.c_int32), ctypes.c_int32,
    ctypes.c_int32, ctypes.c_uint32, ctypes.POINTER(ctypes.c_int32),
    ctypes.POINTER(ctypes.c_float), ctypes.POINTER(ctypes.c_int32)])

REPORT_FIELDS = ("welded_vertices", "dropped_triangles", "components", "hidden_components",
                 "copied_vertices", "unseen_vertices", "visibility_ignored")


def auto_weights(positions, triangles, bone_heads, bone_tails, max_influences=4, smoothing=0,
                 visibility=True, bone_parents=None):
    """Heat-diffusion weights that never leave a vertex without weights.

    positions (V,3), triangles (T,3) vertex indices, bone_heads / bone_tails
    (B,3), all in one space. bone_parents: None or (B,) each bone's parent
    index among them, -1 for none: a weight pruned by max_influences then
    goes to the kept bone nearest its bone in the hierarchy (instead of the
    kept weights being scaled up). Returns (indices (V,K) int32, weights
    (V,K) float32 summing to one per vertex, heaviest first, report dict with
    REPORT_FIELDS: what was welded, dropped, or filled from surroundings).
    """
    p = as_float32(positions, "positions", (None, 3))
    t = as_int32(triangles, "triangles", (None, 3))
    heads = as_float32(bone_heads, "bone_heads", (None, 3))
    tails = as_float32(bone_tails, "bone_tails", (heads.shape[0], 3))
    parents = None if bone_parents is None else as_int32(bone_parents, "bone_parents",
                                                         (heads.shape[0],))
    k = int(max_influences)
    if k < 1:
        raise ValueError("max_influences: must be at least 1, got %d" % k)
    v = p.shape[0]
    indices = np.zeros((v, k), dtype=np.int32)
    weights = np.zeros((v, k), dtype=np.float32)
    report = np.zeros(len(REPORT_FIELDS), dtype=np.int32)
    flags = 0 if visibility else 1
    native.check(native.lib().skinkit_auto_weights(
        v, native.f32(p), t.shape[0], native.i32(t), heads.shape[0], native.f32(heads),
        native.f32(tails), native.i32(parents), k, int(smoothing), flags, native.i32(indices),
        native.f32(weights), native.i32(report)))
    return indices, weights, dict(zip(REPORT_FIELDS, (int(x) for x in report)))
