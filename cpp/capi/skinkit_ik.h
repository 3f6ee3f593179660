/* SPDX-License-Identifier: GPL-3.0-or-later
 * SkinKit C ABI, analytic IK part (two-bone IK, aim). Same rules as
 * skinkit_c.h: never throws, status codes, caller-owned buffers.
 *
 * Batched: each call solves `count` independent chains (or joints); every
 * array holds `count` entries of its stated size, flat and C-contiguous.
 * Positions and directions are armature space (Blender: armature space),
 * doubles; quaternions are 4 doubles w, x, y, z (unit, w >= 0 on output).
 * All inputs are checked before anything is written: on an error status no
 * output has changed, and skinkit_last_error() names the argument and the
 * entry ("soften: must be in [0, 1] (entry 3)"). An output may alias an input
 * of the same layout (in place). See cpp/include/skinkit/ik.hpp for the
 * algorithms. */
#ifndef SKINKIT_IK_H
#define SKINKIT_IK_H

#include <stdint.h>

#include "skinkit_c.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Per-chain scalars of skinkit_two_bone_ik (4 doubles, so an (N, 4) float64
 * array in this field order is an array of them). */
typedef struct skinkit_two_bone_ik_params {
  double soften;      /* [0, 1]: 0 = hard IK; the fraction of the chain length
                         over which the end is eased in (soft IK) */
  double max_stretch; /* >= 1: largest bone length ratio; 1 = rigid bones */
  double weight;      /* [0, 1]: 0 = the input (FK) pose, 1 = full IK */
  double twist;       /* radians, the chain plane's turn about root->target */
} skinkit_two_bone_ik_params;

/* Two-bone IK on count chains root -> mid -> end.
 * root, mid, end: count by 3, the input joint positions (bones must not have
 *                 zero length).
 * target:         count by 3, where each end joint should go.
 * pole:           count by 3, pole positions: the mid joint goes to the
 *                 pole's side of the root->target line, in the plane of root,
 *                 target and pole (turned by twist).
 * bend_axis:      count by 3 or NULL: the input pose's hinge axis, used only
 *                 where the input limb is straight ((mid-root) x (end-mid)
 *                 direction when bent; zero rows mean none).
 * params:         count entries or NULL (then soften 0, max_stretch 1,
 *                 weight 1, twist 0 for all).
 * out_mid, out_end: count by 3, required: the solved joint positions.
 * out_root_rotation, out_mid_rotation: count by 4 or NULL: armature-space delta
 *                 rotations of the upper and lower bones (the lower's
 *                 includes the upper's): mid' - root = stretch *
 *                 R_root (mid - root), end' - mid' = stretch * R_mid (end - mid).
 * out_stretch:    count or NULL: the bone length ratio applied (>= 1).
 * out_reached:    count or NULL: 1 where the output end is on the target
 *                 (within 1e-9 of the chain length), else 0. */
SKINKIT_API int32_t skinkit_two_bone_ik(int32_t count, const double* root, const double* mid,
                                        const double* end, const double* target,
                                        const double* pole, const double* bend_axis,
                                        const skinkit_two_bone_ik_params* params,
                                        double* out_mid, double* out_end,
                                        double* out_root_rotation, double* out_mid_rotation,
                                        double* out_stretch, int32_t* out_reached);

/* Aim (look-at) for count joints: the rotation that points each joint's
 * forward axis, cast from its offset point, through its target, rolled about
 * the joint->target axis so that the up axis comes as close to the pole as
 * it can.
 * joint:          count by 3, joint positions.
 * joint_rotation: count by 4 or NULL (identity): the joints' armature-space
 *                 rotations (unit within 1e-3; normalized).
 * target:         count by 3.
 * forward, up:    count by 3, axes in joint local space (Blender bones point
 *                 along local +Y); non-zero, not parallel.
 * pole:           count by 3, the wanted up direction (a direction, not a
 *                 position); zero or parallel to joint->target keeps the
 *                 input roll.
 * offset:         count by 3 or NULL (zero): the forward ray's origin in
 *                 joint local space.
 * weight:         count or NULL (1): [0, 1], slerp from no correction.
 * out_rotation:   count by 4, required: the armature-space correction q; the
 *                 aimed joint's rotation is q * joint_rotation.
 * out_reached:    count or NULL: 1 where the ray (at weight 1) passes through
 *                 the target; 0 for a target on the joint or too near the
 *                 offset point's side. */
SKINKIT_API int32_t skinkit_aim(int32_t count, const double* joint, const double* joint_rotation,
                                const double* target, const double* forward, const double* up,
                                const double* pole, const double* offset, const double* weight,
                                double* out_rotation, int32_t* out_reached);

#ifdef __cplusplus
}
#endif

#endif /* SKINKIT_IK_H */
