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
import threading

import numpy as np

from .. import native
from .arrays import as_float32, as_int32, as_matrices
from .skin import DQS_SCALE_MODES, METHODS, Skin
from .auto_weights import auto_weights
from .auto_weights import prune as prune_weights
from .ik import aim, two_bone_ik

__all__ = ["Skin", "METHODS", "DQS_SCALE_MODES", "deform", "clear_cache", "lbs", "dqs", "blend",
           "cor", "cor_centers", "auto_weights", "prune_weights", "two_bone_ik", "aim",
           "local_to_armature", "local_to_model", "skinning_matrices", "configure", "runtime_info"]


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

    The bind is cached: a call whose rest positions, normals, bone indices,
    weights, bone count, bind matrices and pruning options hold the same
    values (compared bit for bit, whatever the array objects) as the
    previous call's reuses that call's bound skin, and so do its blend
    factors, centers, or the centers computed from the same triangles and
    sigma. The comparison reads the inputs and the cached copy once, on
    deform's threads (at 1M vertices, 2-3 ms on two cores); the cache keeps
    one bind and a copy of its inputs until the next
    call that differs or clear_cache(). For many frames of one mesh, a Skin
    is still the cheaper way (no comparison at all).
    """
    matrices = as_matrices(skinning_matrices, "skinning_matrices")
    if bind_matrices is None:
        bind = np.broadcast_to(np.eye(4), matrices.shape)
        pose = matrices
    else:
        bind = as_matrices(bind_matrices, "bind_matrices", matrices.shape[0])
        pose = matrices @ bind
    if method == "BLEND" and blend_factors is None:
        raise ValueError("blend_factors: method BLEND needs per-vertex factors")
    if method == "COR" and centers is None and triangles is None:
        raise ValueError("triangles: method COR needs triangles (or centers)")
    positions = as_float32(rest_positions, "rest_positions", (None, 3))
    v = positions.shape[0]
    indices = as_int32(bone_indices, "bone_indices", (v, None))
    weights = as_float32(bone_weights, "bone_weights", (v, indices.shape[1]))
    normals = None if rest_normals is None else as_float32(rest_normals, "rest_normals", (v, 3))
    inputs = (positions, normals, indices, weights, np.ascontiguousarray(bind, np.float64))
    options = (int(max_influences), bool(smooth_pruning))
    if not _cache_lock.acquire(blocking=False):
        # Another thread is using the cached skin: bind afresh.
        with _bind(inputs, options) as skin:
            return _deform_once(skin, None, method, pose, normals, rest_tangents, blend_factors,
                                triangles, centers, dqs_scale)
    try:
        global _cache
        if _cache is None or _cache.options != options or not all(
                _equal_bits(a, b) for a, b in zip(inputs, _cache.inputs)):
            clear_cache()
            originals = (rest_positions, rest_normals, bone_indices, bone_weights,
                         bind_matrices)
            _cache = _CachedBind(_bind(inputs, options), tuple(
                _owned(a, o) for a, o in zip(inputs, originals)), options)
        return _deform_once(_cache.skin, _cache, method, pose, normals, rest_tangents,
                            blend_factors, triangles, centers, dqs_scale)
    finally:
        _cache_lock.release()


def clear_cache():
    """Releases the bind the one-shot functions keep (see deform())."""
    global _cache
    if _cache is not None:
        _cache.skin.close()
        _cache = None


class _CachedBind:
    def __init__(self, skin, inputs, options):
        self.skin = skin
        self.inputs = inputs  # the packed inputs, owned copies
        self.options = options
        self.factors = None  # the blend factors last set
        self.centers = None  # ("centers", array) or ("triangles", array, sigma)


_cache = None
_cache_lock = threading.Lock()


def _bind(inputs, options):
    positions, normals, indices, weights, bind = inputs
    return Skin.from_dense(positions, bind, indices, weights, rest_normals=normals,
                           max_influences=options[0], smooth_pruning=options[1])


def _owned(packed, original):
    """packed itself where packing made it a new array, else a copy."""
    if packed is None:
        return None
    if isinstance(original, np.ndarray) and np.may_share_memory(packed, original):
        return packed.copy()
    return packed


def _equal_bits(a, b):
    """Same shape, dtype and bits (-0 differs from 0; no NaN is equal to
    itself here either way: the inputs are finite). Both are C-contiguous
    (packed inputs or owned copies of them); the library compares their
    bytes in parallel blocks, stopping at the first that differs."""
    if a is None or b is None:
        return a is b
    if a.shape != b.shape or a.dtype != b.dtype:
        return False
    if a.nbytes == 0:
        return True
    equal = ctypes.c_int32(0)
    native.check(native.lib().skinkit_equal_bytes(
        ctypes.c_void_p(a.ctypes.data), ctypes.c_void_p(b.ctypes.data), a.nbytes,
        ctypes.byref(equal)))
    return equal.value == 1


def _deform_once(skin, cache, method, pose, normals, rest_tangents, blend_factors, triangles,
                 centers, dqs_scale):
    if method == "BLEND":
        f = as_float32(blend_factors, "blend_factors", (skin.num_vertices,))
        if cache is None or not _equal_bits(f, cache.factors):
            skin.set_blend_factors(f)
            if cache is not None:
                cache.factors = _owned(f, blend_factors)
    if method == "COR":
        if centers is not None:
            c = as_float32(centers, "centers", (skin.num_vertices, 3))
            if (cache is None or cache.centers is None or cache.centers[0] != "centers"
                    or not _equal_bits(c, cache.centers[1])):
                skin.set_centers(c)
                if cache is not None:
                    cache.centers = ("centers", _owned(c, centers))
        else:
            t = as_int32(triangles, "triangles", (None, 3))
            if (cache is None or cache.centers is None or cache.centers[0] != "triangles"
                    or cache.centers[2] != 0.1 or not _equal_bits(t, cache.centers[1])):
                if cache is not None:
                    cache.centers = None  # if computing fails, nothing stale stays
                skin.compute_centers(t)
                if cache is not None:
                    cache.centers = ("triangles", _owned(t, triangles), 0.1)
    return skin.deform(method, pose, normals=normals is not None, rest_tangents=rest_tangents,
                       dqs_scale=dqs_scale)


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


def local_to_armature(parents, local_matrices):
    """(B,4,4) armature-space matrices from (B,4,4) parent-relative ones.
    parents: (B,) ints, -1 for a root, otherwise parents[i] < i. (The C ABI
    calls it skinkit_local_to_model: "model" there is armature space.)"""
    local = as_matrices(local_matrices, "local_matrices")
    p = as_int32(parents, "parents", (local.shape[0],))
    out = np.empty_like(local)
    native.check(native.lib().skinkit_local_to_model(
        local.shape[0], native.i32(p), native.f64(local), native.f64(out)))
    return out


local_to_model = local_to_armature  # its name before armature space had one name


def skinning_matrices(pose_matrices, rest_matrices):
    """(B,4,4) pose_matrices[i] @ inverse(rest_matrices[i]), both armature space."""
    pose = as_matrices(pose_matrices, "pose_matrices")
    rest = as_matrices(rest_matrices, "rest_matrices", pose.shape[0])
    out = np.empty_like(pose)
    native.check(native.lib().skinkit_skinning_matrices(
        pose.shape[0], native.f64(pose), native.f64(rest), native.f64(out)))
    return out
