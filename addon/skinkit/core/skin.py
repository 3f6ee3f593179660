# SPDX-License-Identifier: GPL-3.0-or-later
"""Skin: a mesh bound to a skeleton (the native bind-time handle), deformed
per frame without allocating in the native library."""

import ctypes

import numpy as np

from .. import native
from .arrays import as_float32, as_int32, as_matrices, as_matrix, output

METHODS = {"LBS": native.METHOD_LBS, "DQS": native.METHOD_DQS, "BLEND": native.METHOD_BLEND,
           "COR": native.METHOD_COR}
# How DQS (and BLEND) treat bone scale: "two_phase" is Kavan et al.'s linear
# phase before the rigid blend and Blender 3.x's Preserve Volume; "pivot" is
# Blender 4.0+'s, which takes each bone's scale about the vertex.
DQS_SCALE_MODES = ("two_phase", "pivot")


def method_code(method):
    try:
        return METHODS[method]
    except KeyError:
        raise ValueError("method: expected one of %s, got %r" % (sorted(METHODS), method)) from None


class _DenseOffsets:
    """CSR offsets 0, K, 2K, ... that from_dense made (no need to check them)."""

    __slots__ = ("array",)

    def __init__(self, array):
        self.array = array


class Skin:
    """A bound skin. Create with Skin(...) or Skin.from_dense(...); release
    with close() or a with-block (also released when garbage collected).

    rest_positions: (V,3) mesh object space. bind_matrices: (B,4,4) bone rest
    matrices in armature space. Influences in CSR form:
    influence_offsets (V+1,), influence_bones and influence_weights (nnz,).
    max_influences: keep the K heaviest per vertex (0 keeps all).
    smooth_pruning: where a vertex has more than K influences, subtract the
    (K+1)-th largest weight before renormalizing (no crease where the set of
    the K heaviest bones changes).
    """

    def __init__(self, rest_positions, bind_matrices, influence_offsets, influence_bones,
                 influence_weights, rest_normals=None, max_influences=0, smooth_pruning=False):
        self._handle = None
        positions = as_float32(rest_positions, "rest_positions", (None, 3))
        v = positions.shape[0]
        normals = None if rest_normals is None else as_float32(rest_normals, "rest_normals", (v, 3))
        bind = as_matrices(bind_matrices, "bind_matrices")
        if isinstance(influence_offsets, _DenseOffsets):
            offsets = influence_offsets.array  # from_dense: 0, K, 2K, ... by construction
        else:
            offsets = as_int32(influence_offsets, "influence_offsets", (v + 1,))
            if v and (offsets[0] != 0 or np.any(np.diff(offsets) < 0)):
                raise ValueError("influence_offsets: must start at 0 and never decrease")
        nnz = int(offsets[-1]) if v else 0
        bones = as_int32(influence_bones, "bone_indices", (None,))
        weights = as_float32(influence_weights, "bone_weights", (bones.shape[0],))
        if bones.shape[0] < nnz:
            raise ValueError("bone_indices: influence_offsets needs %d entries, got %d"
                             % (nnz, bones.shape[0]))
        handle = ctypes.c_void_p()
        native.check(native.lib().skinkit_skin_create(
            v, native.f32(positions), native.f32(normals), bind.shape[0], native.f64(bind),
            native.i32(offsets), native.i32(bones), native.f32(weights), int(max_influences),
            native.BIND_SMOOTH_PRUNING if smooth_pruning else 0, ctypes.byref(handle)))
        self._handle = handle
        self._lib = native.lib()
        self.num_vertices = v
        self.num_bones = bind.shape[0]
        self.has_normals = normals is not None
        self.has_blend_factors = False
        self.has_centers = False
        info = [ctypes.c_int32() for _ in range(3)]
        native.check(self._lib.skinkit_skin_info(
            handle, None, None, *(ctypes.byref(i) for i in info)))
        self.influences_per_vertex, self.pruned_vertices, self.rest_vertices = (
            i.value for i in info)

    @classmethod
    def from_dense(cls, rest_positions, bind_matrices, bone_indices, bone_weights,
                   rest_normals=None, max_influences=0, smooth_pruning=False):
        """Binds (V,K) bone_indices and bone_weights (zero weights are padding)."""
        positions = as_float32(rest_positions, "rest_positions", (None, 3))
        v = positions.shape[0]
        indices = as_int32(bone_indices, "bone_indices", (v, None))
        weights = as_float32(bone_weights, "bone_weights", (v, indices.shape[1]))
        k = indices.shape[1]
        if (v + 1) * k > np.iinfo(np.int32).max:
            raise ValueError("bone_indices: more than 2**31 influences")
        offsets = _DenseOffsets(np.arange(v + 1, dtype=np.int32) * np.int32(k))
        return cls(positions, bind_matrices, offsets, indices.reshape(-1), weights.reshape(-1),
                   rest_normals=rest_normals, max_influences=max_influences,
                   smooth_pruning=smooth_pruning)

    def set_blend_factors(self, factors):
        """Per-vertex LBS -> DQS factors for method 'BLEND': (V,), 0 = LBS,
        1 = DQS, clamped to [0, 1]; None clears them."""
        self._require_open()
        f = None if factors is None else as_float32(factors, "blend_factors", (self.num_vertices,))
        native.check(self._lib.skinkit_skin_set_blend_factors(
            self._handle, self.num_vertices, native.f32(f)))
        self.has_blend_factors = f is not None

    def compute_centers(self, triangles, sigma=0.1):
        """Computes the optimized centers of rotation for method 'COR' from
        the bound rest shape, weights and (T,3) triangles, and keeps them.
        Returns ((V,3) float32 centers, number of vertices that fell back to
        their own position)."""
        self._require_open()
        tris = as_int32(triangles, "triangles", (None, 3))
        centers = np.empty((self.num_vertices, 3), dtype=np.float32)
        fallback = ctypes.c_int32()
        native.check(self._lib.skinkit_skin_compute_centers(
            self._handle, tris.shape[0], native.i32(tris), float(sigma), native.f32(centers),
            ctypes.byref(fallback)))
        self.has_centers = True
        return centers, fallback.value

    def set_centers(self, centers):
        """Sets (V,3) centers of rotation (rest object space), e.g. cached
        from compute_centers; None clears them."""
        self._require_open()
        c = None if centers is None else as_float32(centers, "centers", (self.num_vertices, 3))
        native.check(self._lib.skinkit_skin_set_centers(self._handle, self.num_vertices,
                                                        native.f32(c)))
        self.has_centers = c is not None

    def _require_open(self):
        if self._handle is None:
            raise ValueError("skin: already closed")

    def deform(self, method, pose_matrices, object_to_armature=None, armature_to_object=None,
               normals=False, offsets=False, out=None, out_normals=None, rest_positions=None,
               rest_tangents=None, out_tangents=None, dqs_scale="two_phase"):
        """Deforms one frame.

        method: 'LBS', 'DQS', 'BLEND' (needs set_blend_factors) or 'COR'
        (needs compute_centers or set_centers).
        pose_matrices: (B,4,4) posed bone matrices in armature space.
        object_to_armature / armature_to_object: (4,4) or None (identity); for
        Blender, armature.matrix_world^-1 @ mesh.matrix_world and its inverse.
        rest_positions: (V,3) undeformed shape of this frame (e.g. after shape
        keys) to skin instead of the bound rest shape; offsets are then
        relative to it. offsets=True returns deformed - rest. out / out_normals /
        out_tangents: optional preallocated (V,3) float32 C-contiguous arrays.
        rest_tangents: (V,3) to deform tangents too (they follow each vertex's
        linear map; normals follow its inverse transpose).
        dqs_scale: 'two_phase' or 'pivot' (see DQS_SCALE_MODES).
        Returns positions, or a tuple (positions, normals?, tangents?) with
        the ones asked for.
        """
        self._require_open()
        code = method_code(method)
        if dqs_scale not in DQS_SCALE_MODES:
            raise ValueError("dqs_scale: expected one of %s, got %r" % (DQS_SCALE_MODES, dqs_scale))
        pose = as_matrices(pose_matrices, "pose_matrices", self.num_bones)
        pre = as_matrix(object_to_armature, "object_to_armature")
        post = as_matrix(armature_to_object, "armature_to_object")
        out = self._output(out, "out")
        n_out = None
        if normals:
            if not self.has_normals:
                raise ValueError("normals: this skin was bound without rest_normals")
            n_out = self._output(out_normals, "out_normals")
        tangents = t_out = None
        if rest_tangents is not None:
            tangents = as_float32(rest_tangents, "rest_tangents", (self.num_vertices, 3))
            t_out = self._output(out_tangents, "out_tangents")
        rest = None
        if rest_positions is not None:
            rest = as_float32(rest_positions, "rest_positions", (self.num_vertices, 3))
            if np.shares_memory(rest, out):
                raise ValueError("rest_positions: must not share memory with out")
        flags = (native.OUTPUT_OFFSETS if offsets else 0) | (
            native.DQS_SCALE_PIVOT if dqs_scale == "pivot" else 0)
        native.check(self._lib.skinkit_skin_deform(
            self._handle, code, self.num_bones, native.f64(pose), native.f64(pre),
            native.f64(post), native.f32(rest), flags, native.f32(out), native.f32(n_out),
            native.f32(tangents), native.f32(t_out)))
        extra = ([n_out] if normals else []) + ([t_out] if tangents is not None else [])
        return tuple([out] + extra) if extra else out

    def vertex_matrices(self, method, pose_matrices, object_to_armature=None,
                        armature_to_object=None, dqs_scale="two_phase"):
        """(V,3,4) float32: the affine map each vertex's rest position goes
        through at this pose (rest object space -> deformed object space), for
        inverting the skinning."""
        self._require_open()
        code = method_code(method)
        pose = as_matrices(pose_matrices, "pose_matrices", self.num_bones)
        pre = as_matrix(object_to_armature, "object_to_armature")
        post = as_matrix(armature_to_object, "armature_to_object")
        out = np.empty((self.num_vertices, 3, 4), dtype=np.float32)
        flags = native.DQS_SCALE_PIVOT if dqs_scale == "pivot" else 0
        native.check(self._lib.skinkit_skin_vertex_matrices(
            self._handle, code, self.num_bones, native.f64(pose), native.f64(pre),
            native.f64(post), flags, native.f32(out)))
        return out

    def _output(self, array, name):
        return output(array, name, (self.num_vertices, 3))

    def close(self):
        if self._handle is not None:
            self._lib.skinkit_skin_destroy(self._handle)
            self._handle = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __del__(self):
        self.close()
