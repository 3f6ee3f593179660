# SPDX-License-Identifier: GPL-3.0-or-later
"""SkinKit's numeric API: numpy in, numpy out, no bpy.

    import skinkit.core as sk
    deformed = sk.lbs(rest_positions, skinning_matrices, bone_indices, bone_weights)

Shapes: positions (V,3); matrices (B,4,4) row-major acting on column vectors
(p' = M @ p, Blender's and numpy's convention); indices and weights (V,K).
float32 or float64 in; float32 out. Wrong shapes, dtypes or values raise
ValueError naming the argument.
"""

import ctypes

import numpy as np

from .. import native
from .arrays import as_int32, as_matrices
from .skin import DQS_SCALE_MODES, METHODS, Skin
from .auto_weights import auto_weights
from .ik import aim, two_bone_ik

__all__ = ["Skin", "METHODS", "DQS_SCALE_MODES", "deform", "lbs", "dqs", "blend", "cor",
           "cor_centers", "auto_weights", "two_bone_ik", "aim", "local_to_model", "skinning_matrices", "configure",
           "runtime_info"]


def deform(method, rest_positions, skinning_matrices, bone_indices, bone_weights,
           rest_normals=None, rest_tangents=None, blend_factors=None, triangles=None,
           centers=None, bind_matrices=None, dqs_scale="two_phase", max_influences=0,
           smooth_pruning=False):
    """Skins (V,3) rest_positions with method 'LBS', 'DQS', 'BLEND' or 'COR',
    and (V,3) rest_normals / rest_tangents if given.

    skinning_matrices: (B,4,4), taking rest to deformed in the positions' own
    space; bone_indices (V,K) in [0, B); bone_weights (V,K) >= 0, normalized
    per vertex (a vertex whose weights sum to <= 1e-4 stays at rest).
    BLEND needs blend_factors (V,) in [0, 1] (0 = LBS, 1 = DQS). COR needs
    triangles (T,3) to compute the centers of rotation, or the centers (V,3).
    bind_matrices: (B,4,4) rest bone frames, only for how DQS splits a scaled
    bone (its scale is taken along the bone's Y axis, about its rest head);
    None means identity frames. dqs_scale: 'two_phase' or 'pivot'.
    max_influences / smooth_pruning: see Skin.
    Returns (V,3) float32 positions, or a tuple with normals and/or tangents.
    """
    matrices = as_matrices(skinning_matrices, "skinning_matrices")
    if bind_matrices is None:
        bind = np.broadcast_to(np.eye(4), matrices.shape)
        pose = matrices
    else:
        bind = as_matrices(bind_matrices, "bind_matrices", matrices.shape[0])
        pose = matrices @ bind
    with Skin.from_dense(rest_positions, bind, bone_indices, bone_weights,
                         rest_normals=rest_normals, max_influences=max_influences,
                         smooth_pruning=smooth_pruning) as skin:
        if method == "BLEND":
            if blend_factors is None:
                raise ValueError("blend_factors: method BLEND needs per-vertex factors")
            skin.set_blend_factors(blend_factors)
        if method == "COR":
            if centers is not None:
                skin.set_centers(centers)
            elif triangles is not None:
                skin.compute_centers(triangles)
            else:
                raise ValueError("triangles: method COR needs triangles (or centers)")
        return skin.deform(method, pose, normals=rest_normals is not None,
                           rest_tangents=rest_tangents, dqs_scale=dqs_scale)


def lbs(rest_positions, skinning_matrices, bone_indices, bone_weights, rest_normals=None,
        **options):
    """Linear blend skinning; see deform()."""
    return deform("LBS", rest_positions, skinning_matrices, bone_indices, bone_weights,
                  rest_normals, **options)


def dqs(rest_positions, skinning_matrices, bone_indices, bone_weights, rest_normals=None,
        **options):
    """Dual quaternion skinning; the sign of each bone's quaternion is chosen
    against the vertex's heaviest bone; bone scale goes through a separate
    linear phase. See deform()."""
    return deform("DQS", rest_positions, skinning_matrices, bone_indices, bone_weights,
                  rest_normals, **options)


def blend(rest_positions, skinning_matrices, bone_indices, bone_weights, blend_factors,
          rest_normals=None, **options):
    """Per-vertex blend of LBS and DQS: each vertex's map is
    (1 - f) * LBS + f * DQS, with f = blend_factors (V,) in [0, 1]."""
    return deform("BLEND", rest_positions, skinning_matrices, bone_indices, bone_weights,
                  rest_normals, blend_factors=blend_factors, **options)


def cor(rest_positions, skinning_matrices, bone_indices, bone_weights, triangles=None,
        rest_normals=None, centers=None, **options):
    """Skinning with optimized centers of rotation (Le & Hodgins 2016): the
    rotation of the blended quaternion about each vertex's center, which
    moves as LBS moves it. Give triangles (T,3) or precomputed centers."""
    return deform("COR", rest_positions, skinning_matrices, bone_indices, bone_weights,
                  rest_normals, triangles=triangles, centers=centers, **options)


def cor_centers(rest_positions, triangles, bone_indices, bone_weights, sigma=0.1,
                max_influences=0, smooth_pruning=False):
    """The (V,3) optimized centers of rotation of a mesh, and the number of
    vertices that use their own position (they share no two bones with any
    triangle: COR equals LBS there)."""
    indices = as_int32(bone_indices, "bone_indices", (None, None))
    bind = np.broadcast_to(np.eye(4), (int(indices.max()) + 1 if indices.size else 0, 4, 4))
    with Skin.from_dense(rest_positions, bind, indices, bone_weights,
                         max_influences=max_influences, smooth_pruning=smooth_pruning) as skin:
        return skin.compute_centers(triangles, sigma)


def configure(threads=0, isa=None):
    """Process-wide settings of the native deformer: threads (0: all cores
    or $SKINKIT_THREADS) and instruction set ('scalar', 'avx2', 'avx512' or
    None for the best this CPU has)."""
    codes = {v: k for k, v in native.ISA_NAMES.items()}
    if isa is not None and isa not in codes:
        raise ValueError("isa: expected one of %s or None, got %r" % (sorted(codes), isa))
    native.check(native.lib().skinkit_configure(int(threads), -1 if isa is None else codes[isa]))


def runtime_info():
    """{'isa': name, 'threads': count} the native deformer uses now."""
    isa, threads = ctypes.c_int32(), ctypes.c_int32()
    native.check(native.lib().skinkit_runtime_info(ctypes.byref(isa), ctypes.byref(threads)))
    return {"isa": native.ISA_NAMES.get(isa.value, "?"), "threads": threads.value}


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
