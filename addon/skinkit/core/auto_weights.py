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


def prune(dense, max_influences, positions=None, bone_heads=None, bone_parents=None):
    """(V,B) weights -> (indices (V,K) int32, weights (V,K) float32), the K
    heaviest a vertex, heaviest first, summing to one; for weights edited
    after the solve (the X Mirror's average), with the solver's own rule.

    With bone_parents (as auto_weights') and the positions and bone heads, a
    pruned weight goes to the kept bone nearest its bone in the hierarchy:
    the least sum of the vertex's distances to the heads of the bones on the
    path between the two, their common ancestor excluded (bones in different
    trees: both paths to their roots); equal sums to the heavier kept bone.
    Without them the kept weights are scaled up. Weights of at most 1e-6
    count as none (as the solver's)."""
    dense = np.asarray(dense, dtype=np.float64)
    v, b = dense.shape
    k = int(max_influences)
    if k < 1:
        raise ValueError("max_influences: must be at least 1, got %d" % k)
    order = np.argsort(-dense, axis=1, kind="stable")  # heaviest first, ties by bone
    w_all = np.take_along_axis(dense, order, 1)
    w_all = np.where(w_all > 1e-6, w_all, 0.0)
    idx = order[:, :min(k, b)].copy()
    w = w_all[:, :min(k, b)].copy()
    rows = np.flatnonzero(w_all[:, k] > 0) if b > k else np.zeros(0, dtype=np.int64)
    if bone_parents is not None and rows.size:
        parents = as_int32(bone_parents, "bone_parents", (b,))
        if np.any((parents < -1) | (parents >= b)):
            raise ValueError("bone_parents: each must be -1 or a bone index below %d" % b)
        # Depths by walking every bone up at once (b steps at most: a cycle
        # never ends, and is refused as the solver refuses it).
        depth = np.zeros(b, dtype=np.int64)
        x = parents.astype(np.int64)
        for _ in range(b + 1):
            if not (x >= 0).any():
                break
            depth += x >= 0
            x = np.where(x >= 0, parents[np.maximum(x, 0)], -1)
        else:
            raise ValueError("bone_parents: a bone is its own ancestor")
        parent_of = np.append(parents, -1).astype(np.int64)  # index b (-1): none
        depth_of = np.append(depth, -1)
        heads = np.asarray(bone_heads, dtype=np.float64).reshape(b, 3)
        p = np.asarray(positions, dtype=np.float64).reshape(v, 3)[rows]
        diff = p[:, None, :] - heads[None, :, :]
        dist = np.sqrt(diff[..., 0] * diff[..., 0] + diff[..., 1] * diff[..., 1]
                       + diff[..., 2] * diff[..., 2])
        dist = np.concatenate([dist, np.zeros((len(rows), 1))], 1)  # column b: none
        r = np.arange(len(rows))[:, None]
        kept = idx[rows]
        kept_w = w[rows]
        for j in range(k, b):
            moving = w_all[rows, j]
            if not (moving > 0).any():
                break
            # The path between the pruned bone and each kept one, walked as
            # the solver walks it: up from the deeper (either at equal depth),
            # each step adding the vertex's distance to the head it leaves.
            a = np.repeat(order[rows, j][:, None], kept.shape[1], 1).astype(np.int64)
            c = kept.astype(np.int64)
            cost = np.zeros(a.shape)
            while True:
                apart = a != c
                if not apart.any():
                    break
                ai, ci = np.where(a >= 0, a, b), np.where(c >= 0, c, b)
                from_a = apart & (a >= 0) & ((c < 0) | (depth_of[ai] >= depth_of[ci]))
                from_c = apart & ~from_a
                cost += np.where(from_a, dist[r, ai], 0.0) + np.where(from_c, dist[r, ci], 0.0)
                a = np.where(from_a, parent_of[ai], a)
                c = np.where(from_c, parent_of[ci], c)
            cost = np.where(kept_w > 0, cost, np.inf)
            best = np.argmin(cost, 1)  # first of equals: the heavier kept bone
            kept_w[np.arange(len(rows)), best] += moving
        # Heaviest first again, ties by bone (np.lexsort: the last key first, per row).
        resort = np.lexsort((kept, -kept_w))
        idx[rows] = np.take_along_axis(kept, resort, 1)
        w[rows] = np.take_along_axis(kept_w, resort, 1)
    total = w.sum(1, keepdims=True)
    w = np.where(total > 0, w / np.where(total > 0, total, 1.0), 0.0)
    if b < k:  # fewer bones than slots: empty slots on the heaviest bone, weight 0
        idx = np.concatenate([idx, np.repeat(idx[:, :1], k - b, 1)], 1)
        w = np.concatenate([w, np.zeros((v, k - b))], 1)
    idx = np.where(w > 0, idx, idx[:, :1])
    return idx.astype(np.int32), w.astype(np.float32)
