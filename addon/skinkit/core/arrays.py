# SPDX-License-Identifier: GPL-3.0-or-later
"""Argument checking and packing for the native boundary: every array that
crosses it is C-contiguous, naturally aligned (the C ABI requires both) and
of the exact dtype and shape the C ABI declares. Inputs that are not are
copied; outputs that are not are refused, since the caller expects them filled."""

import numpy as np

_FLOATS = (np.float32, np.float64)


def _shape_text(shape):
    return "(" + ",".join("*" if s is None else str(s) for s in shape) + ")"


def _checked(array, name, shape, kinds):
    if array is None:
        raise ValueError("%s: expected an array, got None" % name)
    a = np.asarray(array)
    if a.dtype.kind not in kinds:
        raise ValueError("%s: expected a %s array, got dtype %s" % (
            name, "float" if kinds == "f" else "integer", a.dtype))
    if shape is not None:
        if a.ndim != len(shape) or any(s is not None and s != n for s, n in zip(shape, a.shape)):
            raise ValueError("%s: expected shape %s, got %s" % (name, _shape_text(shape), a.shape))
    return a


def _packed(a, dtype):
    if a.dtype.type is dtype and a.flags.c_contiguous and a.flags.aligned:
        return a  # as it is (np.require costs microseconds even then)
    # 'A': aligned. ascontiguousarray alone passes a misaligned view through
    # (a numpy array over a byte buffer at an odd offset).
    return np.require(a, dtype=dtype, requirements=("C", "A"))


def output(array, name, shape, dtype=np.float32):
    """A new array of shape, or the caller's, checked to be exactly what the
    native code will write: dtype, shape, C-contiguous, aligned, writeable."""
    if array is None:
        return np.empty(shape, dtype=dtype)
    if (not isinstance(array, np.ndarray) or array.dtype != dtype or array.shape != tuple(shape)
            or not array.flags.c_contiguous or not array.flags.aligned
            or not array.flags.writeable):
        raise ValueError("%s: expected a writeable, aligned, C-contiguous %s array of shape %s"
                         % (name, np.dtype(dtype).name, _shape_text(shape)))
    return array


def as_float32(array, name, shape=None):
    a = _checked(array, name, shape, "f")
    if a.dtype.type not in _FLOATS:
        raise ValueError("%s: expected float32 or float64, got %s" % (name, a.dtype))
    return _packed(a, np.float32)


def as_float64(array, name, shape=None):
    a = _checked(array, name, shape, "f")
    if a.dtype.type not in _FLOATS:
        raise ValueError("%s: expected float32 or float64, got %s" % (name, a.dtype))
    return _packed(a, np.float64)


def as_int32(array, name, shape=None):
    a = _checked(array, name, shape, "iu")
    # int32 values fit by definition: no pass over them (the native side
    # checks their range against what they index).
    if a.dtype != np.int32 and a.size and (a.min() < np.iinfo(np.int32).min
                                           or a.max() > np.iinfo(np.int32).max):
        raise ValueError("%s: values do not fit in int32" % name)
    return _packed(a, np.int32)


def as_matrices(array, name, count=None):
    """(B,4,4) float64, C-contiguous."""
    return as_float64(array, name, (count, 4, 4))


def as_matrix(array, name):
    """One (4,4) float64 matrix or None."""
    if array is None:
        return None
    return as_float64(array, name, (4, 4))
