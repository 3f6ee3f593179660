# SPDX-License-Identifier: GPL-3.0-or-later
"""SkinKit's numeric API: numpy in, numpy out, no bpy.

    import skinkit.core as sk
    deformed = sk.lbs(rest_positions, skinning_matrices, bone_indices, bone_weights)

Shapes: positions (V,3); matrices (B,4,4) row-major acting on column vectors
(p' = M @ p, Blender's and numpy's convention); indices and weights (V,K).
float32 or float64 in; float32 out. Wrong shapes, dtypes or values raise
ValueError naming the argument.
"""

import numpy as np

from .. import native
from .arrays import as_int32, as_matrices
from .skin import METHODS, Skin

__all__ = ["Skin", "METHODS", "deform", "lbs", "dqs", "local_to_model", "skinning_matrices"]


def deform(method, rest_positions, skinning_matrices, bone_indices, bone_weights,
           rest_normals=None):
    """Skins (V,3) rest_positions, and (V,3) rest_normals if given, with
    method 'LBS' or 'DQS'.

    skinning_matrices: (B,4,4), taking rest to deformed in the positions' own
    space; bone_indices (V,K) in [0, B); bone_weights (V,K) >= 0, normalized
    per vertex (a vertex whose weights sum to <= 1e-4 stays at rest).
    Returns (V,3) float32 positions, or (positions, normals) with rest_normals.
    """
    matrices = as_matrices(skinning_matrices, "skinning_matrices")
    identity = np.broadcast_to(np.eye(4), matrices.shape)
    with Skin.from_dense(rest_positions, identity, bone_indices, bone_weights,
                         rest_normals=rest_normals) as skin:
        return skin.deform(method, matrices, normals=rest_normals is not None)


def lbs(rest_positions, skinning_matrices, bone_indices, bone_weights, rest_normals=None):
    """Linear blend skinning; see deform()."""
    return deform("LBS", rest_positions, skinning_matrices, bone_indices, bone_weights,
                  rest_normals)


def dqs(rest_positions, skinning_matrices, bone_indices, bone_weights, rest_normals=None):
    """Dual quaternion skinning; the sign of each bone's quaternion is chosen
    against the vertex's heaviest bone. See deform()."""
    return deform("DQS", rest_positions, skinning_matrices, bone_indices, bone_weights,
                  rest_normals)


def local_to_model(parents, local_matrices):
    """(B,4,4) model-space matrices from (B,4,4) parent-relative ones.
    parents: (B,) ints, -1 for a root, otherwise parents[i] < i."""
    local = as_matrices(local_matrices, "local_matrices")
    p = as_int32(parents, "parents", (local.shape[0],))
    out = np.empty_like(local)
    native.check(native.lib().skinkit_local_to_model(
        local.shape[0], native.i32(p), native.f64(local), native.f64(out)))
    return out


def skinning_matrices(pose_matrices, rest_matrices):
    """(B,4,4) pose_matrices[i] @ inverse(rest_matrices[i]), both model space."""
    pose = as_matrices(pose_matrices, "pose_matrices")
    rest = as_matrices(rest_matrices, "rest_matrices", pose.shape[0])
    out = np.empty_like(pose)
    native.check(native.lib().skinkit_skinning_matrices(
        pose.shape[0], native.f64(pose), native.f64(rest), native.f64(out)))
    return out
