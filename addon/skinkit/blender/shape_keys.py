# SPDX-License-Identifier: GPL-3.0-or-later
"""The undeformed shape the Armature modifier receives when a mesh has shape
keys, evaluated in numpy so SkinKit skins exactly that shape.

Relative keys only (Blender's default): result = reference key + sum over
unmuted keys of value * vertex-group weight * (key - its relative key); with
the object's shape pinned (Shape Key Lock), the active key alone at full
strength. Key deltas are read once at bind time; per frame only the values are.
"""

import numpy as np

from .weights import dense_weights


def _coords(block, count):
    co = np.empty(count * 3, dtype=np.float32)
    block.data.foreach_get("co", co)
    return co.reshape(-1, 3)


class ShapeKeyRest:
    """Bind-time snapshot of obj's shape keys. `supported` is False for
    absolute keys (binding.limitations() says so); `present` is False when
    there are none."""

    def __init__(self, obj):
        key = obj.data.shape_keys
        self.present = key is not None and len(key.key_blocks) > 0
        self.supported = self.present and key.use_relative
        if not self.supported:
            return
        count = len(obj.data.vertices)
        blocks = list(key.key_blocks)
        self.names = [kb.name for kb in blocks]
        coords = {kb.name: _coords(kb, count) for kb in blocks}
        self.reference = key.reference_key.name
        self.base = coords[self.reference]
        weights = dense_weights(obj, sorted({kb.vertex_group for kb in blocks if kb.vertex_group}))
        self.deltas = []  # per block: (vertex indices, (n,3) weighted delta) or None
        for kb in blocks:
            if kb.name == self.reference:
                self.deltas.append(None)
                continue
            delta = coords[kb.name] - coords[kb.relative_key.name]
            if kb.vertex_group:
                delta = delta * weights[kb.vertex_group][:, None]
            nz = np.flatnonzero(np.any(delta != 0.0, axis=1))
            self.deltas.append((nz, np.ascontiguousarray(delta[nz])))
        self.absolute = {kb.name: coords[kb.name] for kb in blocks}
        self.vgroup = {kb.name: (weights[kb.vertex_group] if kb.vertex_group else None)
                       for kb in blocks}
        self.out = np.empty_like(self.base)

    def state(self, obj):
        """What this frame's shape depends on: (effective key values, 0 for
        muted ones, float32; pinned key index or -1)."""
        blocks = obj.data.shape_keys.key_blocks
        vals = np.array([0.0 if kb.mute else kb.value for kb in blocks], dtype=np.float32)
        pinned = obj.active_shape_key_index if obj.show_only_shape_key else -1
        return vals, pinned

    def rest(self, state):
        """(V,3) float32 undeformed shape for a state() (a reused buffer)."""
        vals, pinned = state
        out = self.out
        np.copyto(out, self.base)
        if pinned >= 0:
            name = self.names[min(pinned, len(self.names) - 1)]
            w = self.vgroup[name]
            delta = self.absolute[name] - self.base
            out += delta if w is None else delta * w[:, None]
        else:
            for value, entry in zip(vals, self.deltas):
                if entry is not None and value != 0.0:
                    idx, delta = entry
                    out[idx] += value * delta
        return out
