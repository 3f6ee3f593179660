# SPDX-License-Identifier: GPL-3.0-or-later
"""Pose-space deformation (Lewis, Cordner & Fong 2000) without Blender:
pose readers on bone rotations, radial basis functions over sample poses,
and the exact inversion of a skinning so a sculpted posed shape becomes a
bind-space delta.

Rotations are unit quaternions (w, x, y, z), a bone's local rotation
relative to its rest; Blender bones point along their local +Y.
"""

import numpy as np

from .. import native
from .arrays import as_float32, as_float64, output

READERS = ("SWING", "TWIST", "BOTH")
KERNELS = ("GAUSSIAN", "THIN_PLATE", "MULTIQUADRIC", "LINEAR")


def _normalize(q):
    q = np.asarray(q, dtype=np.float64)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def swing_twist(q, axis=(0.0, 1.0, 0.0)):
    """(swing, twist) with q = swing * twist, twist a rotation about axis."""
    q = _normalize(q)
    axis = np.asarray(axis, dtype=np.float64)
    proj = np.sum(q[..., 1:] * axis, axis=-1, keepdims=True) * axis
    twist = np.concatenate([q[..., :1], proj], axis=-1)
    n = np.linalg.norm(twist, axis=-1, keepdims=True)
    twist = np.where(n > 1e-12, twist / np.maximum(n, 1e-300), np.array([1.0, 0.0, 0.0, 0.0]))
    swing = _mul(q, _conj(twist))
    return swing, twist


def _conj(q):
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def _mul(a, b):
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack([aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw],
                    axis=-1)


def read(q, reader):
    """What a pose reader sees of rotation(s) q: the swing (the bone's
    direction), the twist about the bone, or the whole rotation."""
    if reader not in READERS:
        raise ValueError("reader: expected one of %s, got %r" % (READERS, reader))
    if reader == "BOTH":
        return _normalize(q)
    swing, twist = swing_twist(q)
    return swing if reader == "SWING" else twist


def distance(a, b):
    """Angle between rotations, radians, summed over drivers as a Euclidean
    norm: a, b (..., D, 4). q and -q are the same rotation."""
    dot = np.abs(np.sum(_normalize(a) * _normalize(b), axis=-1)).clip(0.0, 1.0)
    return np.sqrt(np.sum((2.0 * np.arccos(dot)) ** 2, axis=-1))


def kernel(r, name, radius):
    r = np.asarray(r, dtype=np.float64)
    e = max(float(radius), 1e-9)
    if name == "GAUSSIAN":
        return np.exp(-(r / e) ** 2)
    if name == "THIN_PLATE":
        x = r / e
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(x > 0, x * x * np.log(np.maximum(x, 1e-300)), 0.0)
    if name == "MULTIQUADRIC":
        return np.sqrt(1.0 + (r / e) ** 2)
    if name == "LINEAR":
        return r / e
    raise ValueError("kernel: expected one of %s, got %r" % (KERNELS, name))


class RBF:
    """Interpolates C outputs over S sample poses of D driver rotations, with
    the rest pose (identity rotations, all outputs 0) as an implicit sample.

    samples (S,D,4); values (S,C); radius <= 0: automatic (the mean distance
    between the samples, rest included); regularization adds to the diagonal.
    """

    def __init__(self, samples, values, kernel_name="GAUSSIAN", radius=0.0, reader="BOTH",
                 regularization=1e-8):
        samples = _normalize(as_float64(samples, "samples", (None, None, 4)))
        values = as_float64(values, "values", (samples.shape[0], None))
        if kernel_name not in KERNELS:
            raise ValueError("kernel: expected one of %s, got %r" % (KERNELS, kernel_name))
        self.reader = reader
        self.kernel_name = kernel_name
        rest = np.zeros((1,) + samples.shape[1:])
        rest[..., 0] = 1.0
        self.samples = read(np.concatenate([rest, samples]), reader)
        self.values = np.concatenate([np.zeros((1, values.shape[1])), values])
        d = distance(self.samples[:, None], self.samples[None, :])
        if radius > 0:
            self.radius = float(radius)
        else:
            off = d[~np.eye(len(d), dtype=bool)]
            self.radius = float(off.mean()) if off.size else 1.0
        phi = kernel(d, kernel_name, self.radius) + regularization * np.eye(len(d))
        self.coefficients = np.linalg.solve(phi, self.values)

    def __call__(self, rotations):
        """(C,) outputs at driver rotations (D,4)."""
        q = np.asarray(rotations, dtype=np.float64)
        if self.reader != "BOTH":
            q = read(q, self.reader)
        q = q / np.linalg.norm(q, axis=-1, keepdims=True)
        dot = np.abs((self.samples * q).sum(-1)).clip(0.0, 1.0)  # (S+1, D)
        r = np.sqrt(((2.0 * np.arccos(dot)) ** 2).sum(-1))
        return kernel(r, self.kernel_name, self.radius) @ self.coefficients


def invert(matrices, target, base):
    """The bind-space delta that makes each vertex's map (V,3,4) take
    base + delta (V,3) to target (V,3): delta = A^-1 (target - t) - base."""
    m = as_float64(matrices, "matrices", (None, 3, 4))
    t = as_float64(target, "target", (m.shape[0], 3))
    b = as_float64(base, "base", (m.shape[0], 3))
    local = np.linalg.solve(m[:, :, :3], (t - m[:, :, 3])[..., None])[..., 0]
    return (local - b).astype(np.float32)


def apply(deltas, weights, base, out=None):
    """base (V,3) + sum_c weights[c] deltas[c] (C,V,3), natively in one pass
    (zero weights skipped). deltas must be C-contiguous float32 (it is not
    copied when it is)."""
    d = as_float32(deltas, "deltas", (None, None, 3))
    w = as_float32(np.asarray(weights, dtype=np.float32).reshape(-1), "weights", (d.shape[0],))
    b = as_float32(base, "base", (d.shape[1], 3))
    out = output(out, "out", b.shape)
    native.check(native.lib().skinkit_apply_deltas(d.shape[0], d.shape[1], native.f32(d),
                                                   native.f32(w), native.f32(b), native.f32(out)))
    return out
