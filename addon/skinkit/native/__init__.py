# SPDX-License-Identifier: GPL-3.0-or-later
"""The one gateway to the native libraries: loads each once, declares every
signature, and turns status codes into Python exceptions.

- libskinkit: skinning, correctives' deltas, automatic weights, IK (lib());
- libskinkit_osd: OpenSubdiv stencils for subdivided bakes (osd()), a
  separate library so that everything else works where OpenSubdiv's
  libosdCPU is not installed.

No bpy here. The libraries are looked for beside this file (where the build
puts them) unless SKINKIT_LIBRARY names another path for libskinkit.
"""

import ctypes
import os
import sys

import numpy as np

ABI_VERSION = 4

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
    "skinkit_equal_bytes": (_c_int32, [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int64,
                                       _p_int32]),
    "skinkit_runtime_info": (_c_int32, [_p_int32, _p_int32]),
    "skinkit_local_to_model": (_c_int32, [_c_int32, _p_int32, _p_double, _p_double]),
    "skinkit_skinning_matrices": (_c_int32, [_c_int32, _p_double, _p_double, _p_double]),
}


_OSD_SIGNATURES = {
    "skinkit_osd_last_error": (ctypes.c_char_p, []),
    "skinkit_subdivider_create": (_c_int32, [
        _c_int32, _c_int32, _p_int32, _p_int32, _c_int32, _p_int32, _p_float, _c_int32, _c_int32,
        ctypes.POINTER(ctypes.c_void_p)]),
    "skinkit_subdivider_destroy": (None, [ctypes.c_void_p]),
    "skinkit_subdivider_info": (_c_int32, [ctypes.c_void_p, _p_int32, _p_int32]),
    "skinkit_subdivider_faces": (_c_int32, [ctypes.c_void_p, _p_int32]),
    "skinkit_subdivider_apply": (_c_int32, [ctypes.c_void_p, _p_float, _p_float]),
}


def _beside(stem):
    here = os.path.dirname(os.path.abspath(__file__))
    name = {"win32": stem + ".dll", "darwin": "lib%s.dylib" % stem}.get(sys.platform,
                                                                      "lib%s.so" % stem)
    return os.path.join(here, name)


def library_path():
    return os.environ.get("SKINKIT_LIBRARY") or _beside("skinkit")


def _load(path, signatures, missing, unloadable):
    """Loads path and declares signatures; SkinKitError with the given
    messages (formatted with the path, and the loader's error) otherwise."""
    if not os.path.exists(path):
        raise SkinKitError(missing % path)
    try:
        loaded = ctypes.CDLL(path)
    except OSError as e:
        raise SkinKitError(unloadable % (path, e)) from None
    for name, (restype, argtypes) in signatures.items():
        fn = getattr(loaded, name)
        fn.restype = restype
        fn.argtypes = argtypes
    return loaded


_lib = None
_osd = None


def lib():
    """The loaded libskinkit with checked signatures (loaded on first use)."""
    global _lib
    if _lib is None:
        path = library_path()
        loaded = _load(path, _SIGNATURES,
                       "SkinKit's native library is missing (%s); build the add-on with CMake "
                       "or install the packaged skinkit.zip",
                       "SkinKit's native library %s could not load: %s")
        version = loaded.skinkit_abi_version()
        if version != ABI_VERSION:
            raise SkinKitError(
                "SkinKit's native library %s has ABI version %d, this add-on expects %d"
                % (path, version, ABI_VERSION))
        _lib = loaded
    return _lib


def osd():
    """The loaded libskinkit_osd (subdivision), loaded on first use."""
    global _osd
    if _osd is None:
        _osd = _load(_beside("skinkit_osd"), _OSD_SIGNATURES,
                     "SkinKit was built without OpenSubdiv (libosd-dev): subdivision is not "
                     "available (%s is missing)",
                     "SkinKit's subdivision library %s could not load (is OpenSubdiv's "
                     "libosdCPU installed?): %s")
    return _osd


def declare(name, restype, argtypes):
    """Adds the signature of one more entry point (for modules that own a
    part of the ABI, e.g. core/ik.py); checked when the library loads."""
    _SIGNATURES[name] = (restype, argtypes)
    if _lib is not None:
        fn = getattr(_lib, name)
        fn.restype = restype
        fn.argtypes = argtypes


def _raise(status, message):
    if status == ERROR_INVALID_ARGUMENT:
        raise ValueError(message)
    if status == ERROR_OUT_OF_MEMORY:
        raise MemoryError(message)
    raise SkinKitError(message or "SkinKit internal error")


def check_osd(status):
    """check() for libskinkit_osd's entry points (the same status codes)."""
    if status != OK:
        _raise(status, osd().skinkit_osd_last_error().decode("utf-8", "replace"))


def check(status):
    """Raises for a non-zero status, with the library's message."""
    if status == OK:
        return
    _raise(status, lib().skinkit_last_error().decode("utf-8", "replace"))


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
        if array.flags.writeable and array.size:
            # A reference to the array's first element over its own buffer
            # (keeping the array alive, as data_as does): a fifth of
            # data_as's cost, which was most of a small mesh's frame.
            return ctypes.byref(ctype.from_buffer(array))
        return array.ctypes.data_as(pointer_type)
    pointer_type = ctypes.POINTER(ctype)
    return convert


f32 = _pointer(ctypes.c_float, np.float32)
f64 = _pointer(ctypes.c_double, np.float64)
i32 = _pointer(ctypes.c_int32, np.int32)
