# SPDX-License-Identifier: GPL-3.0-or-later
"""The undeformed shape the Armature modifier receives when a mesh has shape
keys, evaluated in numpy so SkinKit skins exactly that shape.

Relative keys only (Blender's default): result = reference key + sum over
unmuted keys of value * vertex-group weight * (key - its relative key); a
mask group that no longer exists masks nothing, as in Blender. With the
object's shape pinned (Shape Key Lock), the active key alone at full
strength, or the reference key if that key is muted. Key coordinates are read
once; per frame only the values are, from the evaluated key (animation and
drivers as the depsgraph being evaluated sees them, renders included).
"""

import numpy as np

from .weights import dense_weights


def _coords(block, count):
    co = np.empty(count * 3, dtype=np.float32)
    block.data.foreach_get("co", co)
    return co.reshape(-1, 3)


def signature(obj):
    """What the snapshot depends on besides coordinates and values: which keys
    exist, how they relate, their masks. None when the mesh has no keys."""
    key = obj.data.shape_keys
    if key is None:
        return None
    groups = obj.vertex_groups
    return (key.use_relative, key.reference_key.name if key.reference_key else "",
            tuple((kb.name, kb.relative_key.name, kb.vertex_group, kb.vertex_group in groups)
                  for kb in key.key_blocks))


def state(obj, depsgraph):
    """What a frame's shape depends on: (effective key values, 0 for muted
    ones, float32; pinned key index or -1), read from the evaluated key. None
    when the mesh has no shape keys."""
    key = obj.data.shape_keys
    if key is None or not len(key.key_blocks):
        return None
    blocks = key.evaluated_get(depsgraph).key_blocks
    mutes = [kb.mute for kb in blocks]
    vals = np.array([0.0 if m else kb.value for m, kb in zip(mutes, blocks)], dtype=np.float32)
    pinned = -1
    if obj.show_only_shape_key:
        pinned = min(max(obj.active_shape_key_index, 0), len(mutes) - 1)
        if mutes[pinned]:
            pinned = list(key.key_blocks).index(key.reference_key)
    return vals, pinned


class ShapeKeyRest:
    """Snapshot of obj's shape keys. `supported` is False for absolute keys
    (binding.limitations() says so); `present` is False when there are none."""

    def __init__(self, obj):
        key = obj.data.shape_keys
        self.signature = signature(obj)
        self.present = key is not None and len(key.key_blocks) > 0
        self.supported = self.present and key.use_relative
        if not self.supported:
            return
        count = len(obj.data.vertices)
        blocks = list(key.key_blocks)
        self.names = [kb.name for kb in blocks]
        coords = {kb.name: _coords(kb, count) for kb in blocks}
        self.reference = self.names.index(key.reference_key.name)
        self.base = coords[key.reference_key.name]
        masks = sorted({kb.vertex_group for kb in blocks
                        if kb.vertex_group and kb.vertex_group in obj.vertex_groups})
        weights = dense_weights(obj, masks)
        self.mask = [weights.get(kb.vertex_group) for kb in blocks]  # None: no mask
        self.deltas = []  # per block: (vertex indices, (n,3) masked delta) or None
        for i, kb in enumerate(blocks):
            if i == self.reference:
                self.deltas.append(None)
                continue
            delta = coords[kb.name] - coords[kb.relative_key.name]
            if self.mask[i] is not None:
                delta = delta * self.mask[i][:, None]
            nz = np.flatnonzero(np.any(delta != 0.0, axis=1))
            self.deltas.append((nz, np.ascontiguousarray(delta[nz])))
        self.absolute = [coords[n] for n in self.names]
        self.out = np.empty_like(self.base)
        self._computed = None  # the state self.out holds

    def state(self, obj, depsgraph):
        return state(obj, depsgraph)

    def rest(self, state):
        """(V,3) float32 undeformed shape for a state() (a reused buffer,
        recomputed only when the state changed)."""
        vals, pinned = state
        key = (vals.tobytes(), pinned)
        out = self.out
        if key == self._computed:
            return out
        self._computed = key
        np.copyto(out, self.base)
        if pinned >= 0:
            if pinned != self.reference:
                delta = self.absolute[pinned] - self.base
                mask = self.mask[pinned]
                out += delta if mask is None else delta * mask[:, None]
        else:
            for value, entry in zip(vals, self.deltas):
                if entry is not None and value != 0.0:
                    idx, delta = entry
                    out[idx] += value * delta
        return out
