# SPDX-License-Identifier: GPL-3.0-or-later
"""Pose-space correctives of a bound mesh: sculpted posed shapes turned into
bind-space deltas by inverting the skinning in use exactly, and driven live
by radial basis functions of the driver bones' rotations.

Storage (saved in the .blend): each corrective is an entry of
Object.skinkit.correctives (drivers with their sample rotations, kernel,
radius, reader, mute) plus a muted shape key "SkinKit: <name>" holding basis
+ delta, so the mesh's own shape keys keep working and the file opens without
the add-on. Correctives with the same drivers, reader, kernel and radius
share one RBF, whose samples are their poses (and the rest pose, where all
are zero), so each is exact at its own pose and zero at the others'.
"""

import numpy as np

from ...core import psd

KEY_PREFIX = "SkinKit: "


def key_name(corrective_name):
    return KEY_PREFIX + corrective_name


def local_rotation(pose_bone):
    """A pose bone's local rotation (its matrix_basis) as (w, x, y, z)."""
    return tuple(pose_bone.matrix_basis.to_quaternion())


def posed_bones(arm, threshold=1e-3):
    """Names of the bones rotated away from rest by more than threshold rad."""
    out = []
    for pb in arm.pose.bones:
        q = np.array(local_rotation(pb))
        if 2.0 * np.arccos(min(1.0, abs(q[0]))) > threshold:
            out.append(pb.name)
    return out


def _signature(obj):
    """Everything the evaluated correctives depend on. Shape-key data is not
    hashed per frame: the operators that write a corrective's key bump
    Object.skinkit.corrective_revision instead."""
    keys = obj.data.shape_keys
    present = tuple(sorted(b.name for b in keys.key_blocks)) if keys is not None else ()
    return (obj.skinkit.corrective_revision, present,
            tuple((c.name, c.mute, c.kernel, round(c.radius, 9), c.reader,
                   tuple((d.name, tuple(round(x, 9) for x in d.rotation)) for d in c.drivers))
                  for c in obj.skinkit.correctives))


def changed(obj):
    """Call after writing a corrective's shape key."""
    obj.skinkit.corrective_revision += 1


class Correctives:
    """The evaluated state of an object's correctives: deltas (C,V,3) and
    their RBF groups; rebuilt when the settings change."""

    def __init__(self, obj):
        self.signature = _signature(obj)
        self.names = []
        self.deltas = None
        self.groups = []  # (RBF, member indices, driver names)
        mesh = obj.data
        keys = mesh.shape_keys
        count = len(mesh.vertices)
        basis = np.empty(count * 3, dtype=np.float32)
        mesh.vertices.foreach_get("co", basis)
        deltas = []
        grouped = {}
        for c in obj.skinkit.correctives:
            if c.mute or not len(c.drivers):
                continue
            block = keys.key_blocks.get(key_name(c.name)) if keys is not None else None
            if block is None:
                continue
            co = np.empty(count * 3, dtype=np.float32)
            block.data.foreach_get("co", co)
            deltas.append((co - basis).reshape(-1, 3))
            self.names.append(c.name)
            key = (tuple(d.name for d in c.drivers), c.reader, c.kernel, round(c.radius, 9))
            grouped.setdefault(key, []).append((len(deltas) - 1, [tuple(d.rotation) for d in c.drivers]))
        if deltas:
            self.deltas = np.ascontiguousarray(np.stack(deltas), dtype=np.float32)
        for (drivers, reader, kernel, radius), members in grouped.items():
            samples = np.array([m[1] for m in members], dtype=np.float64)
            rbf = psd.RBF(samples, np.eye(len(members)), kernel, radius, reader)
            self.groups.append((rbf, [m[0] for m in members], list(drivers)))

    @property
    def empty(self):
        return self.deltas is None

    def weights(self, arm_pose_bones):
        """(C,) weights at the pose of arm_pose_bones (evaluated pose bones)."""
        w = np.zeros(len(self.names))
        for rbf, members, drivers in self.groups:
            rotations = []
            for name in drivers:
                pb = arm_pose_bones.get(name)
                rotations.append(local_rotation(pb) if pb is not None else (1.0, 0.0, 0.0, 0.0))
            w[members] = rbf(np.array(rotations))
        return w

    def apply(self, base, weights):
        """base (V,3) + the weighted deltas, float32."""
        return psd.apply(self.deltas, weights, np.asarray(base, dtype=np.float32))


def current(obj, cached):
    """The Correctives of obj, reusing `cached` if its settings are unchanged."""
    if not len(obj.skinkit.correctives):
        return None
    if cached is not None and cached.signature == _signature(obj):
        return cached
    return Correctives(obj)
