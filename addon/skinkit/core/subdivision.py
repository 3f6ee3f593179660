# SPDX-License-Identifier: GPL-3.0-or-later
"""Catmull-Clark refinement of a (skinned) cage through OpenSubdiv stencils,
built once per topology and applied per frame. Uses libskinkit_osd (beside
the main library), which links OpenSubdiv's libosdCPU."""

import ctypes
import os

import numpy as np

from .arrays import as_float32, as_int32, output

_lib = None


def library():
    global _lib
    if _lib is None:
        here = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "native")
        path = os.path.join(here, "libskinkit_osd.so")
        if not os.path.exists(path):
            raise RuntimeError("SkinKit was built without OpenSubdiv (libosd-dev): subdivision "
                               "is not available")
        try:
            lib = ctypes.CDLL(path)
        except OSError as e:
            raise RuntimeError("SkinKit's subdivision library could not load (is OpenSubdiv's "
                               "libosdCPU installed?): %s" % e) from None
        p_i32, p_f32 = ctypes.POINTER(ctypes.c_int32), ctypes.POINTER(ctypes.c_float)
        c_i32 = ctypes.c_int32
        for name, res, args in (
                ("skinkit_subdivider_create", c_i32, [c_i32, c_i32, p_i32, p_i32, c_i32, p_i32,
                                                      p_f32, c_i32, c_i32,
                                                      ctypes.POINTER(ctypes.c_void_p)]),
                ("skinkit_subdivider_destroy", None, [ctypes.c_void_p]),
                ("skinkit_subdivider_info", c_i32, [ctypes.c_void_p, p_i32, p_i32]),
                ("skinkit_subdivider_faces", c_i32, [ctypes.c_void_p, p_i32]),
                ("skinkit_subdivider_apply", c_i32, [ctypes.c_void_p, p_f32, p_f32]),
                ("skinkit_osd_last_error", ctypes.c_char_p, [])):
            fn = getattr(lib, name)
            fn.restype, fn.argtypes = res, args
        _lib = lib
    return _lib


def _check(status):
    if status != 0:
        message = library().skinkit_osd_last_error().decode("utf-8", "replace")
        raise (ValueError if status == 1 else RuntimeError)(message)


BOUNDARIES = {"ALL": 0, "PRESERVE_CORNERS": 1}


class Subdivider:
    """Refines a cage of num_vertices points with faces (face_sizes (F,),
    face_indices (sum,)) `level` times; creases: (C,2) vertex pairs and
    (C,) weights in [0, 1] (Blender's edge crease). boundary: 'ALL' or
    'PRESERVE_CORNERS', as the Subdivision Surface modifier's Boundary Smooth.
    """

    def __init__(self, num_vertices, face_sizes, face_indices, level, crease_edges=None,
                 crease_weights=None, boundary="ALL"):
        lib = library()
        sizes = as_int32(face_sizes, "face_sizes", (None,))
        indices = as_int32(face_indices, "face_indices", (None,))
        edges = as_int32(np.zeros((0, 2), np.int32) if crease_edges is None else crease_edges,
                         "crease_edges", (None, 2))
        weights = as_float32(np.zeros(0, np.float32) if crease_weights is None else crease_weights,
                             "crease_weights", (edges.shape[0],))
        if boundary not in BOUNDARIES:
            raise ValueError("boundary: expected one of %s, got %r" % (sorted(BOUNDARIES), boundary))
        handle = ctypes.c_void_p()
        f = lambda a, t: a.ctypes.data_as(ctypes.POINTER(t))  # noqa: E731
        _check(lib.skinkit_subdivider_create(
            int(num_vertices), sizes.shape[0], f(sizes, ctypes.c_int32), f(indices, ctypes.c_int32),
            edges.shape[0], f(edges, ctypes.c_int32), f(weights, ctypes.c_float), int(level),
            BOUNDARIES[boundary], ctypes.byref(handle)))
        self._handle = handle
        self._lib = lib
        self.control = int(num_vertices)
        nv, nf = ctypes.c_int32(), ctypes.c_int32()
        _check(lib.skinkit_subdivider_info(handle, ctypes.byref(nv), ctypes.byref(nf)))
        self.num_vertices, self.num_faces = nv.value, nf.value

    def faces(self):
        """(F,4) int32 quads of the refined mesh."""
        out = np.empty((self.num_faces, 4), dtype=np.int32)
        _check(self._lib.skinkit_subdivider_faces(
            self._handle, out.ctypes.data_as(ctypes.POINTER(ctypes.c_int32))))
        return out

    def apply(self, cage, out=None):
        """(refined vertices, 3) float32 from the (control, 3) cage."""
        c = as_float32(cage, "cage", (self.control, 3))
        out = output(out, "out", (self.num_vertices, 3))
        _check(self._lib.skinkit_subdivider_apply(
            self._handle, c.ctypes.data_as(ctypes.POINTER(ctypes.c_float)),
            out.ctypes.data_as(ctypes.POINTER(ctypes.c_float))))
        return out

    def close(self):
        if getattr(self, "_handle", None) is not None:
            self._lib.skinkit_subdivider_destroy(self._handle)
            self._handle = None

    def __del__(self):
        self.close()
