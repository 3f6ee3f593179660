# SPDX-License-Identifier: GPL-3.0-or-later
"""Analytic IK on numpy arrays: exact two-bone IK (pole, twist, soft IK,
stretch, FK/IK weight) and aim. No bpy.

    from skinkit.core import ik
    new_mid, new_end = ik.two_bone_ik(hip, knee, ankle, foot_target, knee_pole, soften=0.1)

Conventions:
- every position and direction is in one armature space (Blender: the
  armature's object space, where pose_bone.head and pose_bone.matrix live);
- quaternions are (w, x, y, z), unit, with w >= 0;
- Blender bones point along their local +Y axis (aim's default forward) and
  roll about it (local +Z is aim's default up);
- batched: each positional argument is (N,3) for N chains or (3,) for one,
  broadcast against each other; per-chain scalars are scalars or (N,);
  results are float64, (N,...) or, when nothing was batched, single values;
- float32 or float64 (integers too) accepted; wrong shapes and NaN or out of
  range values raise ValueError naming the argument (the native library's
  message adds the entry: "soften: must be in [0, 1] (entry 3)").
The algorithms are described in cpp/include/skinkit/ik.hpp.
"""

import ctypes

import numpy as np

from .. import native
from .arrays import as_float64

__all__ = ["two_bone_ik", "aim"]

_p_double = ctypes.POINTER(ctypes.c_double)
_p_int32 = ctypes.POINTER(ctypes.c_int32)

native.declare("skinkit_two_bone_ik", ctypes.c_int32, [
    ctypes.c_int32, _p_double, _p_double, _p_double, _p_double, _p_double, _p_double,
    _p_double,  # skinkit_two_bone_ik_params: 4 doubles per chain
    _p_double, _p_double, _p_double, _p_double, _p_double, _p_int32])
native.declare("skinkit_aim", ctypes.c_int32, [
    ctypes.c_int32, _p_double, _p_double, _p_double, _p_double, _p_double, _p_double,
    _p_double, _p_double, _p_double, _p_int32])


def _floats(value, name):
    a = np.asarray(value)
    if a.dtype.kind in "iu":
        a = a.astype(np.float64)
    # (ascontiguousarray makes a scalar (1,): keep its shape.)
    return as_float64(a, name).reshape(a.shape)


def _rows(value, name, width):
    """(width,) -> (array, None); (N,width) -> (array, N)."""
    a = _floats(value, name)
    if a.ndim == 1 and a.shape[0] == width:
        return a, None
    if a.ndim == 2 and a.shape[1] == width:
        return a, a.shape[0]
    raise ValueError("%s: expected shape (%d,) or (*,%d), got %s" % (name, width, width, a.shape))


def _per_chain(value, name):
    """A scalar -> (array, None); (N,) -> (array, N)."""
    a = _floats(value, name)
    if a.ndim == 0:
        return a, None
    if a.ndim == 1:
        return a, a.shape[0]
    raise ValueError("%s: expected a scalar or shape (*,), got %s" % (name, a.shape))


def _broadcast(named):
    """Checks that every batched argument has the same N; returns the
    arguments broadcast to it (C-contiguous float64), N, and whether any
    argument was batched. named: list of (name, (array, n_or_None), trailing)."""
    count, first = None, None
    for name, (_, n), _ in named:
        if n is None:
            continue
        if count is None:
            count, first = n, name
        elif n != count:
            raise ValueError("%s: has %d entries, but %s has %d" % (name, n, first, count))
    batched = count is not None
    n = count if batched else 1
    if n > np.iinfo(np.int32).max:
        raise ValueError("%s: too many entries (%d)" % (first, n))
    out = []
    for _, (a, _), trailing in named:
        out.append(np.ascontiguousarray(np.broadcast_to(a, (n,) + trailing)))
    return out, n, batched


def two_bone_ik(root, mid, end, target, pole, soften=0.0, max_stretch=1.0, weight=1.0,
                twist=0.0, full=False, *, bend_axis=None):
    """Solves two-bone chains root -> mid -> end (hip/knee/ankle,
    shoulder/elbow/wrist) so that the end joint reaches target exactly when
    it can. Returns (new_mid, new_end), the solved joint positions; the root
    stays where it is.

    root, mid, end: the input (FK) joint positions; neither bone may have
        zero length.
    target: where the end should go.
    pole: a pole target position: the mid joint goes into the plane of root,
        target and pole, on the pole's side of the root->target line (for a
        pole direction v, pass root + v). On that line the input mid joint's
        side is kept (then bend_axis, then a fixed perpendicular).
    soften: [0, 1], soft IK: with chain length L = l1 + l2, targets beyond
        ds = L * (1 - soften) are eased in, d' = ds + (L - ds) *
        (1 - exp(-(d - ds) / (L - ds))), so the limb never snaps straight;
        0 is hard IK.
    max_stretch: >= 1, the largest ratio the bones may grow by (uniformly):
        stretch = clamp(d / d', 1, max_stretch) makes up what soft IK or the
        chain's length leaves short; 1 keeps the bones rigid.
    weight: [0, 1], blend from the input pose (0) to the IK pose (1): each
        joint's rotation correction is scaled (slerp from identity).
    twist: radians, turns the chain plane about the root->target axis.
    full: also return a dict (see below).
    bend_axis: optional (N,3)/(3,): the input pose's hinge axis, used only
        where the input limb is straight (it decides the bones' roll then).

    With full=True returns (new_mid, new_end, info), info holding
    'root_rotation' and 'mid_rotation' ((N,4) w, x, y, z: armature-space delta
    rotations of the upper and lower bones: new_mid - root = stretch *
    R_root (mid - root), new_end - new_mid = stretch * R_mid (end - mid);
    R_mid includes R_root), 'reached' ((N,) bool: the end is on the target,
    within 1e-9 of the chain length) and 'stretch' ((N,) the ratio applied).
    """
    named = [
        ("root", _rows(root, "root", 3), (3,)),
        ("mid", _rows(mid, "mid", 3), (3,)),
        ("end", _rows(end, "end", 3), (3,)),
        ("target", _rows(target, "target", 3), (3,)),
        ("pole", _rows(pole, "pole", 3), (3,)),
        ("soften", _per_chain(soften, "soften"), ()),
        ("max_stretch", _per_chain(max_stretch, "max_stretch"), ()),
        ("weight", _per_chain(weight, "weight"), ()),
        ("twist", _per_chain(twist, "twist"), ()),
    ]
    if bend_axis is not None:
        named.append(("bend_axis", _rows(bend_axis, "bend_axis", 3), (3,)))
    arrays, n, batched = _broadcast(named)
    root_a, mid_a, end_a, target_a, pole_a = arrays[:5]
    params = np.ascontiguousarray(np.stack(arrays[5:9], axis=1))  # (N,4)
    axis_a = arrays[9] if bend_axis is not None else None

    new_mid = np.empty((n, 3))
    new_end = np.empty((n, 3))
    root_rotation = np.empty((n, 4)) if full else None
    mid_rotation = np.empty((n, 4)) if full else None
    stretch = np.empty(n) if full else None
    reached = np.empty(n, dtype=np.int32) if full else None
    f64 = native.f64
    native.check(native.lib().skinkit_two_bone_ik(
        n, f64(root_a), f64(mid_a), f64(end_a), f64(target_a), f64(pole_a), f64(axis_a),
        f64(params), f64(new_mid), f64(new_end), f64(root_rotation), f64(mid_rotation),
        f64(stretch), native.i32(reached)))
    if not full:
        return (new_mid, new_end) if batched else (new_mid[0], new_end[0])
    info = {"root_rotation": root_rotation, "mid_rotation": mid_rotation,
            "reached": reached.astype(bool), "stretch": stretch}
    if batched:
        return new_mid, new_end, info
    return new_mid[0], new_end[0], {key: value[0] for key, value in info.items()}


def aim(joint, target, forward=(0.0, 1.0, 0.0), up=(0.0, 0.0, 1.0), pole=(0.0, 0.0, 1.0),
        joint_rotation=None, offset=(0.0, 0.0, 0.0), weight=1.0):
    """Aims joints at targets: returns the armature-space rotation corrections q
    ((N,4) or (4,), w, x, y, z) that turn each joint so that its forward
    axis, cast from its offset point, passes through its target, rolled about
    the joint->target axis so that its up axis comes as close to the pole as
    it can (with no offset and up perpendicular to forward: up lies in the
    plane of forward and pole, on the pole's side).

    The aimed joint's armature-space rotation is q * joint_rotation (quaternion
    product); with joint_rotation None (identity) q is that rotation itself.

    joint: joint positions. target: target positions.
    forward, up: axes in the joint's local space (Blender bones: +Y along the
        bone, +Z its roll axis); any length > 0, not parallel.
    pole: the wanted up direction in armature space (a direction, not a
        position); zero, or parallel to joint->target, keeps the input roll.
    joint_rotation: None or (4,)/(N,4) w, x, y, z unit quaternions, the
        joints' armature-space rotations (Blender: pose_bone.matrix's rotation).
    offset: the forward ray's origin in joint local space (e.g. the eyes on
        a head joint).
    weight: scalar or (N,) in [0, 1]: the correction's angle is scaled
        (slerp from identity).
    A target on the joint gives identity; one nearer the forward line than
    the offset allows gives the closest direction.
    """
    named = [
        ("joint", _rows(joint, "joint", 3), (3,)),
        ("target", _rows(target, "target", 3), (3,)),
        ("forward", _rows(forward, "forward", 3), (3,)),
        ("up", _rows(up, "up", 3), (3,)),
        ("pole", _rows(pole, "pole", 3), (3,)),
        ("offset", _rows(offset, "offset", 3), (3,)),
        ("weight", _per_chain(weight, "weight"), ()),
    ]
    if joint_rotation is not None:
        named.append(("joint_rotation", _rows(joint_rotation, "joint_rotation", 4), (4,)))
    arrays, n, batched = _broadcast(named)
    joint_a, target_a, forward_a, up_a, pole_a, offset_a, weight_a = arrays[:7]
    rotation_a = arrays[7] if joint_rotation is not None else None
    out = np.empty((n, 4))
    f64 = native.f64
    native.check(native.lib().skinkit_aim(
        n, f64(joint_a), f64(rotation_a), f64(target_a), f64(forward_a), f64(up_a), f64(pole_a),
        f64(offset_a), f64(weight_a), f64(out), None))
    return out if batched else out[0]
