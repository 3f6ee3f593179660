# SPDX-License-Identifier: GPL-3.0-or-later
"""The one gateway to the native library: loads it once, declares every
signature, and turns status codes into Python exceptions.

No bpy here. The library is looked for beside this file (where the build
puts it) unless SKINKIT_LIBRARY names another path.
"""

import ctypes
import os
import sys

import numpy as np

ABI_VERSION = 2

OK = 0
ERROR_INVALID_ARGUMENT = 1
ERROR_OUT_OF_MEMORY = 2
ERROR_INTERNAL = 3

METHOD_LBS = 0
METHOD_DQS = 1
METHOD_BLEND = 2
METHOD_COR = 3

BIND_SMOOTH_PRUNING = 1

OUTPUT_OFFSETS = 1
DQS_SCALE_PIVOT = 2

ISA_NAMES = {0: "scalar", 1: "avx2", 2: "avx512"}


class SkinKitError(RuntimeError):
    """The native library failed for a reason other than bad input."""


_c_int32 = ctypes.c_int32
_p_float = ctypes.POINTER(ctypes.c_float)
_p_double = ctypes.POINTER(ctypes.c_double)
_p_int32 = ctypes.POINTER(ctypes.c_int32)
_p_skin = ctypes.c_void_p

_SIGNATURES = {
    "skinkit_abi_version": (_c_int32, []),
    "skinkit_last_error": (ctypes.c_char_p, []),
    "skinkit_skin_create": (_c_int32, [
        _c_int32, _p_float, _p_float, _c_int32, _p_double,
        _p_int32, _p_int32, _p_float, _c_int32, ctypes.c_uint32, ctypes.POINTER(_p_skin)]),
    "skinkit_skin_set_blend_factors": (_c_int32, [_p_skin, _c_int32, _p_float]),
    "skinkit_skin_set_centers": (_c_int32, [_p_skin, _c_int32, _p_float]),
    "skinkit_skin_compute_centers": (_c_int32, [
        _p_skin, _c_int32, _p_int32, ctypes.c_float, _p_float, _p_int32]),
    "skinkit_skin_destroy": (None, [_p_skin]),
    "skinkit_skin_info": (_c_int32, [
        _p_skin, _p_int32, _p_int32, _p_int32, _p_int32, _p_int32]),
    "skinkit_skin_deform": (_c_int32, [
        _p_skin, _c_int32, _c_int32, _p_double, _p_double, _p_double, _p_float,
        ctypes.c_uint32, _p_float, _p_float, _p_float, _p_float]),
    "skinkit_skin_vertex_matrices": (_c_int32, [
        _p_skin, _c_int32, _c_int32, _p_double, _p_double, _p_double, ctypes.c_uint32, _p_float]),
    "skinkit_apply_deltas": (_c_int32, [_c_int32, _c_int32, _p_float, _p_float, _p_float,
                                        _p_float]),
    "skinkit_configure": (_c_int32, [_c_int32, _c_int32]),
    "skinkit_runtime_info": (_c_int32, [_p_int32, _p_int32]),
    "skinkit_local_to_model": (_c_int32, [_c_int32, _p_int32, _p_double, _p_double]),
    "skinkit_skinning_matrices": (_c_int32, [_c_int32, _p_double, _p_double, _p_double]),
}


def library_path():
    override = os.environ.get("SKINKIT_LIBRARY")
    if override:
        return override
    here = os.path.dirname(os.path.abspath(__file__))
    name = {"win32": "skinkit.dll", "darwin": "libskinkit.dylib"}.get(sys.platform, "libskinkit.so")
    return os.path.join(here, name)


_lib = None


def lib():
    """The loaded library with checked signatures (loaded on first use)."""
    global _lib
    if _lib is None:
        path = library_path()
        if not os.path.exists(path):
            raise SkinKitError(
                "SkinKit's native library is missing (%s); build the add-on with CMake "
                "or install the packaged skinkit.zip" % path)
        loaded = ctypes.CDLL(path)
        for name, (restype, argtypes) in _SIGNATURES.items():
            fn = getattr(loaded, name)
            fn.restype = restype
            fn.argtypes = argtypes
        version = loaded.skinkit_abi_version()
        if version != ABI_VERSION:
            raise SkinKitError(
                "SkinKit's native library %s has ABI version %d, this add-on expects %d"
                % (path, version, ABI_VERSION))
        _lib = loaded
    return _lib


def declare(name, restype, argtypes):
    """Adds the signature of one more entry point (for modules that own a
    part of the ABI, e.g. core/ik.py); checked when the library loads."""
    _SIGNATURES[name] = (restype, argtypes)
    if _lib is not None:
        fn = getattr(_lib, name)
        fn.restype = restype
        fn.argtypes = argtypes


def check(status):
    """Raises for a non-zero status, with the library's message."""
    if status == OK:
        return
    message = lib().skinkit_last_error().decode("utf-8", "replace")
    if status == ERROR_INVALID_ARGUMENT:
        raise ValueError(message)
    if status == ERROR_OUT_OF_MEMORY:
        raise MemoryError(message)
    raise SkinKitError(message or "SkinKit internal error")


def _pointer(ctype, dtype):
    def convert(array):
        """A ctypes pointer to a C-contiguous, aligned numpy array of exactly
        this type (None stays None). The last guard at the boundary: callers
        pack and size-check arrays first (skinkit.core.arrays); one that slips
        through unpacked is refused here rather than misread natively."""
        if array is None:
            return None
        if (not isinstance(array, np.ndarray) or array.dtype != dtype
                or not array.flags.c_contiguous or not array.flags.aligned):
            raise TypeError("SkinKit internal error: an unpacked array reached the native "
                            "library (%s)" % getattr(array, "dtype", type(array).__name__))
        return array.ctypes.data_as(ctypes.POINTER(ctype))
    return convert


f32 = _pointer(ctypes.c_float, np.float32)
f64 = _pointer(ctypes.c_double, np.float64)
i32 = _pointer(ctypes.c_int32, np.int32)
