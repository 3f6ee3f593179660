# SPDX-License-Identifier: GPL-3.0-or-later
"""The armature as a binding depends on it: which bones deform the mesh, and
a signature of their rest data."""

import numpy as np


def armature_signature(arm_obj):
    """What the binding depends on in the armature's rest data: every bone's
    rest matrix, Deform flag and B-Bone segment count (not names), and the
    rest shape of every B-Bone's segments (curve, ease, handles)."""
    bones = arm_obj.data.bones
    matrices = np.empty(len(bones) * 16, dtype=np.float32)
    bones.foreach_get("matrix_local", matrices)
    deform = np.empty(len(bones), dtype=bool)
    bones.foreach_get("use_deform", deform)
    segments = np.empty(len(bones), dtype=np.int32)
    bones.foreach_get("bbone_segments", segments)
    parts = [matrices.tobytes(), deform.tobytes(), segments.tobytes()]
    for i in np.flatnonzero(segments > 1):
        pb = arm_obj.pose.bones.get(bones[int(i)].name)
        if pb is not None:
            parts.append(np.array([pb.bbone_segment_matrix(a, rest=True)
                                   for a in range(int(segments[i]) + 1)], dtype=np.float32).tobytes())
    return b"".join(parts)


def deform_bone_names(obj, arm_obj):
    """Deform bones that have a vertex group on obj, in the armature's bone order.
    Groups matching no bone, and bones with Deform off, are ignored, as the
    Armature modifier ignores them."""
    groups = {g.name for g in obj.vertex_groups}
    return [b.name for b in arm_obj.data.bones if b.use_deform and b.name in groups]
