# SPDX-License-Identifier: GPL-3.0-or-later
"""Deform slots: what the native skin sees as bones.

A plain bone is one slot. A B-Bone with S segments is S+1 slots, one per
segment joint, as in Blender's Armature modifier (armature_deform.c,
b_bone_deform): a vertex weighted to the bone is split between the two joints
around its position along the bone, y / length, linearly; joint a deforms by
    D_a = pose_mat @ P_a @ inv(R_a) @ inv(arm_mat)
with P_a and R_a the joint's pose and rest matrices in bone space
(PoseBone.bbone_segment_matrix). SkinKit passes pose_mat @ P_a as the slot's
pose matrix and arm_mat @ R_a as its bind matrix, so the native skin's
pose @ inv(bind) is exactly D_a. The split depends on where the vertex lies
in armature space, so it is redone if the mesh moves relative to the armature.
"""

import numpy as np


def _matrix(m):
    return np.array(m, dtype=np.float64)


class BoneSlots:
    def __init__(self, arm_obj, bone_names):
        bones = arm_obj.data.bones
        self.bone_names = list(bone_names)
        self.first = []     # first slot of each bound bone
        self.segments = []  # B-Bone segments of each bound bone (0 for a plain bone)
        count = 0
        for name in self.bone_names:
            segments = bones[name].bbone_segments if bones[name].bbone_segments > 1 else 0
            self.first.append(count)
            self.segments.append(segments)
            count += segments + 1 if segments else 1
        self.count = count
        self.has_bbones = any(self.segments)

    def bind_matrices(self, arm_eval):
        """(slots,4,4) bind matrices, armature space."""
        out = np.empty((self.count, 4, 4), dtype=np.float64)
        for name, first, segments in zip(self.bone_names, self.first, self.segments):
            arm_mat = _matrix(arm_eval.data.bones[name].matrix_local)
            if not segments:
                out[first] = arm_mat
                continue
            pb = arm_eval.pose.bones[name]
            for a in range(segments + 1):
                out[first + a] = arm_mat @ _matrix(pb.bbone_segment_matrix(a, rest=True))
        return out

    def pose_matrices(self, arm_eval, bone_pose):
        """(slots,4,4) from (B,4,4) pose_bone.matrix of the bound bones."""
        if not self.has_bbones:
            return bone_pose
        out = np.empty((self.count, 4, 4), dtype=np.float64)
        pose_bones = arm_eval.pose.bones
        for i, (name, first, segments) in enumerate(zip(self.bone_names, self.first, self.segments)):
            if not segments:
                out[first] = bone_pose[i]
                continue
            pb = pose_bones[name]
            for a in range(segments + 1):
                out[first + a] = bone_pose[i] @ _matrix(pb.bbone_segment_matrix(a, rest=False))
        return out

    def split_influences(self, arm_obj, influences, positions_armature):
        """Influences over bound bones -> Influences over slots. positions_armature:
        (V,3) rest positions in armature space (where the split is decided)."""
        offsets, bones, weights = influences
        if not self.has_bbones:
            return offsets, bones, weights
        vertex = np.repeat(np.arange(len(offsets) - 1), np.diff(offsets))
        first = np.asarray(self.first)[bones]
        segments = np.asarray(self.segments)[bones]
        # Position along each influencing bone, in bone space (Blender: y / length).
        along = np.zeros(len(bones))
        for slot, name in enumerate(self.bone_names):
            if not self.segments[slot]:
                continue
            rows = np.flatnonzero(bones == slot)
            b = arm_obj.data.bones[name]
            inv = np.linalg.inv(_matrix(b.matrix_local))
            y = positions_armature[vertex[rows]] @ inv[1, :3] + inv[1, 3]
            along[rows] = np.clip(y / max(b.length, 1e-12), 0.0, 1.0)
        pre_blend = along * segments
        index = np.clip(np.floor(pre_blend), 0, segments).astype(np.int64)
        blend = np.clip(pre_blend - index, 0.0, 1.0)
        bbone = segments > 0
        # Plain bones: one entry on their slot. B-Bones: two, on joints index and index+1.
        slot_a = np.where(bbone, first + index, first)
        w_a = np.where(bbone, weights * (1.0 - blend), weights)
        slot_b = np.where(bbone, first + np.minimum(index + 1, segments), first)
        w_b = np.where(bbone, weights * blend, 0.0)
        new_bones = np.stack([slot_a, slot_b], 1).reshape(-1).astype(np.int32)
        new_weights = np.stack([w_a, w_b], 1).reshape(-1).astype(np.float32)
        return offsets * 2, new_bones, new_weights
