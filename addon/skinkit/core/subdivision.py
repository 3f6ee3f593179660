# SPDX-License-Identifier: GPL-3.0-or-later
"""Catmull-Clark refinement of a (skinned) cage through OpenSubdiv stencils,
built once per topology and applied per frame. Uses libskinkit_osd (beside
the main library), which links OpenSubdiv's libosdCPU."""

import ctypes

import numpy as np

from .. import native
from .arrays import as_float32, as_int32, output


BOUNDARIES = {"ALL": 0, "PRESERVE_CORNERS": 1}


class Subdivider:
    """Refines a cage of num_vertices points with faces (face_sizes (F,),
    face_indices (sum,)) `level` times; creases: (C,2) vertex pairs and
    (C,) weights in [0, 1] (Blender's edge crease). boundary: 'ALL' or
    'PRESERVE_CORNERS', as the Subdivision Surface modifier's Boundary Smooth.
    """

    def __init__(self, num_vertices, face_sizes, face_indices, level, crease_edges=None,
                 crease_weights=None, boundary="ALL"):
        lib = native.osd()
        sizes = as_int32(face_sizes, "face_sizes", (None,))
        indices = as_int32(face_indices, "face_indices", (None,))
        edges = as_int32(np.zeros((0, 2), np.int32) if crease_edges is None else crease_edges,
                         "crease_edges", (None, 2))
        weights = as_float32(np.zeros(0, np.float32) if crease_weights is None else crease_weights,
                             "crease_weights", (edges.shape[0],))
        if boundary not in BOUNDARIES:
            raise ValueError("boundary: expected one of %s, got %r" % (sorted(BOUNDARIES), boundary))
        handle = ctypes.c_void_p()
        native.check_osd(lib.skinkit_subdivider_create(
            int(num_vertices), sizes.shape[0], native.i32(sizes), native.i32(indices),
            edges.shape[0], native.i32(edges), native.f32(weights), int(level),
            BOUNDARIES[boundary], ctypes.byref(handle)))
        self._handle = handle
        self._lib = lib
        self.control = int(num_vertices)
        nv, nf = ctypes.c_int32(), ctypes.c_int32()
        native.check_osd(lib.skinkit_subdivider_info(handle, ctypes.byref(nv), ctypes.byref(nf)))
        self.num_vertices, self.num_faces = nv.value, nf.value

    def faces(self):
        """(F,4) int32 quads of the refined mesh."""
        out = np.empty((self.num_faces, 4), dtype=np.int32)
        native.check_osd(self._lib.skinkit_subdivider_faces(self._handle, native.i32(out)))
        return out

    def apply(self, cage, out=None):
        """(refined vertices, 3) float32 from the (control, 3) cage."""
        c = as_float32(cage, "cage", (self.control, 3))
        out = output(out, "out", (self.num_vertices, 3))
        native.check_osd(self._lib.skinkit_subdivider_apply(self._handle, native.f32(c),
                                                            native.f32(out)))
        return out

    def close(self):
        if getattr(self, "_handle", None) is not None:
            self._lib.skinkit_subdivider_destroy(self._handle)
            self._handle = None

    def __del__(self):
        self.close()
