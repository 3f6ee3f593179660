# SPDX-License-Identifier: GPL-3.0-or-later
"""Blender's pose evaluation of an FK rig, in numpy (no bpy): a pose bone's
local matrix from its channels and the parent rule that puts it onto its
parent's pose. Used by the bake's fast path (poses straight from F-curves,
no scene evaluation) and by IK (the frame a solved basis is applied in).

All matrices are row-major (4,4) float64 as numpy reads mathutils
matrices; leading dimensions broadcast (frames, bones).

Blender's rules, from its pose evaluation (BKE_pchan_to_mat4 and
BKE_bone_parent_transform_calc_from_matrices):

- a bone's local matrix (matrix_basis) is T(location) @ R @ diag(scale);
  quaternions are normalized first; axis-angle is (angle, x, y, z) with the
  axis normalized (a zero axis is no rotation); a *connected* bone ignores
  its location channels;
- with full inheritance (Inherit Rotation on, Inherit Scale 'FULL', Local
  Location on) the pose matrix is
      root:  pose = rest @ basis
      child: pose = parent_pose @ inv(parent_rest) @ rest @ basis
  where rest is Bone.matrix_local (armature space);
- without Inherit Rotation ("hinge") the rotation and scale are taken from
  the parent's *rest* matrix (scaled per axis by the parent pose's scale for
  Inherit Scale 'FULL', by its cube-root volume for 'AVERAGE', unscaled for
  'NONE' and 'NONE_LEGACY') while the location still follows the parent's
  pose; without Local Location the location channels are applied in the
  parent's (posed) axes without the bone's rest rotation.

Other Inherit Scale modes with Inherit Rotation on ('NONE', 'AVERAGE',
'ALIGNED', 'FIX_SHEAR') orthogonalize the parent's matrix in Blender's own
way and are not reproduced: supported() says so, and the bake then lets
Blender evaluate the pose.
"""

import numpy as np

EULER_ORDERS = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")
HINGE_SCALE_MODES = ("FULL", "NONE", "NONE_LEGACY", "AVERAGE")


def quaternion_matrices(q):
    """(...,3,3) rotations of (...,4) quaternions (w, x, y, z), normalized
    first as Blender's pose evaluation does (its normalize_qt turns a zero
    quaternion into (0, 1, 0, 0), half a turn about X)."""
    q = np.asarray(q, dtype=np.float64)
    norm = np.linalg.norm(q, axis=-1, keepdims=True)
    unit = np.where(norm > 0.0, q / np.where(norm > 0.0, norm, 1.0), [0.0, 1.0, 0.0, 0.0])
    w, x, y, z = np.moveaxis(unit, -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], -2)


def axis_angle_matrices(axis_angle):
    """(...,3,3) rotations of (...,4) (angle, x, y, z), Blender's
    rotation_axis_angle: the axis normalized, a zero axis no rotation."""
    a = np.asarray(axis_angle, dtype=np.float64)
    angle, axis = a[..., 0], a[..., 1:]
    norm = np.linalg.norm(axis, axis=-1)
    ok = norm > 0.0
    half = np.where(ok, angle, 0.0) * 0.5
    unit = axis / np.where(ok, norm, 1.0)[..., None]
    q = np.concatenate([np.cos(half)[..., None], unit * np.sin(half)[..., None]], -1)
    return quaternion_matrices(q)  # a unit quaternion: normalizing changes nothing


def _axis_matrix(axis, angle):
    c, s = np.cos(angle), np.sin(angle)
    one, zero = np.ones_like(angle), np.zeros_like(angle)
    rows = {
        "X": ((one, zero, zero), (zero, c, -s), (zero, s, c)),
        "Y": ((c, zero, s), (zero, one, zero), (-s, zero, c)),
        "Z": ((c, -s, zero), (s, c, zero), (zero, zero, one)),
    }[axis]
    return np.stack([np.stack(r, -1) for r in rows], -2)


def euler_matrices(euler, order="XYZ"):
    """(...,3,3) rotations of (...,3) Euler angles (radians, one per axis X,
    Y, Z) in Blender's order: 'XYZ' turns about X first, then Y, then Z,
    R = Rz @ Ry @ Rx."""
    if order not in EULER_ORDERS:
        raise ValueError("Euler order must be one of %s, got %r" % (", ".join(EULER_ORDERS), order))
    e = np.asarray(euler, dtype=np.float64)
    index = {"X": 0, "Y": 1, "Z": 2}
    out = _axis_matrix(order[0], e[..., index[order[0]]])
    for axis in order[1:]:
        out = _axis_matrix(axis, e[..., index[axis]]) @ out
    return out


def rotation_matrices(mode, values):
    """(...,3,3) from a pose bone's rotation_mode and its channel values:
    'QUATERNION' (w,x,y,z), 'AXIS_ANGLE' (angle,x,y,z) or an Euler order."""
    if mode == "QUATERNION":
        return quaternion_matrices(values)
    if mode == "AXIS_ANGLE":
        return axis_angle_matrices(values)
    return euler_matrices(values, mode)


def basis_matrices(location, rotation, scale, connected=False):
    """(...,4,4) local matrices T(location) @ R @ diag(scale) from (...,3)
    location, (...,3,3) rotation and (...,3) scale; a connected bone keeps
    no location (Blender ignores its location channels)."""
    rotation = np.asarray(rotation, dtype=np.float64)
    scale = np.asarray(scale, dtype=np.float64)
    location = np.asarray(location, dtype=np.float64)
    shape = np.broadcast_shapes(rotation.shape[:-2], scale.shape[:-1], location.shape[:-1])
    out = np.zeros(shape + (4, 4))
    out[..., :3, :3] = rotation * scale[..., None, :]
    if not connected:
        out[..., :3, 3] = location
    out[..., 3, 3] = 1.0
    return out


def offset(parent_rest, rest):
    """A child's rest matrix in its parent's rest space, inv(parent_rest) @ rest."""
    return np.linalg.inv(np.asarray(parent_rest, dtype=np.float64)) @ np.asarray(rest, np.float64)


def supported(inherit_rotation=True, inherit_scale="FULL"):
    """Whether parent_transform reproduces Blender for these options."""
    return inherit_scale == "FULL" or (not inherit_rotation and inherit_scale in HINGE_SCALE_MODES)


def _column_lengths(m):
    return np.linalg.norm(m[..., :3, :3], axis=-2)


def parent_transform(rest, parent_rest=None, parent_pose=None, inherit_rotation=True,
                     inherit_scale="FULL", local_location=True):
    """(rotscale, loc): the two (...,4,4) matrices a bone's basis is applied
    with (pose = rotscale @ basis, its translation replaced by loc @ the
    basis' translation); see apply(). parent_rest/parent_pose None: a root
    bone. Raises ValueError for the options supported() rejects."""
    rest = np.asarray(rest, dtype=np.float64)
    if parent_pose is None:
        rotscale = rest
        if local_location:
            return rotscale, rotscale
        loc = np.broadcast_to(np.eye(4), rest.shape).copy()
        loc[..., :3, 3] = rest[..., :3, 3]
        return rotscale, loc
    if not supported(inherit_rotation, inherit_scale):
        raise ValueError("Inherit Scale %r with Inherit Rotation is not reproduced" % inherit_scale)
    parent_rest = np.asarray(parent_rest, dtype=np.float64)
    parent_pose = np.asarray(parent_pose, dtype=np.float64)
    offs = offset(parent_rest, rest)
    full = inherit_rotation and inherit_scale == "FULL"
    if full:
        rotscale = parent_pose @ offs
    else:  # hinge: the parent's rest axes, scaled as the mode says
        tmat = np.broadcast_to(parent_rest, parent_pose.shape).copy()
        if inherit_scale == "FULL":
            tmat[..., :3, :3] *= _column_lengths(parent_pose)[..., None, :]
        elif inherit_scale == "AVERAGE":
            volume = np.abs(np.linalg.det(parent_pose[..., :3, :3]))
            tmat[..., :3, :3] *= np.cbrt(volume)[..., None, None]
        rotscale = tmat @ offs
    if not local_location:
        loc = np.broadcast_to(np.eye(4), parent_pose.shape).copy()
        loc[..., :3, :3] = parent_pose[..., :3, :3]
        loc[..., :3, 3] = (parent_pose @ offs)[..., :3, 3]
    elif full:
        loc = rotscale
    else:
        loc = parent_pose @ offs
    return rotscale, loc


def apply(rotscale, loc, basis):
    """A bone's pose matrix from parent_transform() and its (...,4,4) basis."""
    basis = np.asarray(basis, dtype=np.float64)
    out = rotscale @ basis
    out[..., :3, 3] = (loc[..., :3, :3] @ basis[..., :3, 3, None])[..., 0] + loc[..., :3, 3]
    return out


def parent_frame(rest, parent_rest=None, parent_pose=None):
    """The armature-space frame a bone's basis is applied in with full
    inheritance: rest for a root, parent_pose @ inv(parent_rest) @ rest for a
    child (pose = parent_frame @ basis)."""
    rest = np.asarray(rest, dtype=np.float64)
    if parent_pose is None:
        return rest.copy()
    return np.asarray(parent_pose, dtype=np.float64) @ offset(parent_rest, rest)


class Bone:
    """What the parent rule needs of one bone: rest (Bone.matrix_local),
    parent (index into the bone list, parents first; -1 for a root) and its
    inheritance options."""

    __slots__ = ("rest", "parent", "inherit_rotation", "inherit_scale", "local_location")

    def __init__(self, rest, parent=-1, inherit_rotation=True, inherit_scale="FULL",
                 local_location=True):
        self.rest = np.asarray(rest, dtype=np.float64)
        self.parent = parent
        self.inherit_rotation = inherit_rotation
        self.inherit_scale = inherit_scale
        self.local_location = local_location


def pose_matrices(bones, bases):
    """(...,B,4,4) armature-space pose matrices of bones (a list of Bone,
    parents before children) from their (...,B,4,4) bases: Blender's pose
    without constraints."""
    bases = np.asarray(bases, dtype=np.float64)
    out = np.empty_like(bases)
    for i, b in enumerate(bones):
        if b.parent >= i:
            raise ValueError("bone %d: its parent %d must come before it" % (i, b.parent))
        if b.parent < 0:
            rotscale, loc = parent_transform(b.rest, local_location=b.local_location)
        else:
            p = bones[b.parent]
            rotscale, loc = parent_transform(b.rest, p.rest, out[..., b.parent, :, :],
                                             b.inherit_rotation, b.inherit_scale,
                                             b.local_location)
        out[..., i, :, :] = apply(rotscale, loc, bases[..., i, :, :])
    return out
