# SPDX-License-Identifier: GPL-3.0-or-later
"""IK chains on armatures: analytic two-bone IK solved live (before SkinKit's
skinning, in the same handlers) and baked to sparse FK keys.

A chain (Object.skinkit.ik_chains on an armature object) names an upper and
a lower bone (the lower a child of the upper) and optionally an end bone (its
head is the effector; without one, the lower bone's tail), a target and a
pole (objects, or bones of an armature object), a pole angle, soften,
maximum stretch and an FK/IK blend. Per update the chain's FK pose (the
animated rotation if the bones are keyed, otherwise their pose when the
chain was last enabled) goes through skinkit.core.ik.two_bone_ik, and the two
bones' matrix_basis are written so that Blender draws and deforms with the
solved pose. Writing is skipped when nothing changed, so the update that the
write itself causes ends the loop.
"""

import bpy
import numpy as np
from mathutils import Matrix, Quaternion, Vector

from ....core import ik as core_ik
from ....core import pose as core_pose
from ... import compat

_fk = {}       # (armature name, bone name) -> the FK matrix_basis under the IK
_written = {}  # (armature name, bone name) -> the matrix_basis IK last wrote


def _fk_basis(arm, pb):
    """The FK matrix_basis of pb: what it holds now, unless that is what IK
    itself wrote last (then the FK it was solved from). So animation, a user
    posing the bone, and undo all count as new FK, and solving again from
    IK's own output never happens (which would drift and never settle)."""
    key = (arm.name, pb.name)
    current = pb.matrix_basis
    written = _written.get(key)
    if written is None or key not in _fk or not _close(current, written, 1e-5):
        _fk[key] = current.copy()
    return _fk[key]


def forget_all():
    _fk.clear()
    _written.clear()
    status.clear()


def forget_fk(arm):
    for key in [k for k in _fk if k[0] == arm.name]:
        del _fk[key]
    for key in [k for k in _written if k[0] == arm.name]:
        del _written[key]


def _point(obj, bone_name, arm):
    """World position of an object (or one of its bones' head) in arm's space."""
    if obj is None:
        return None
    if bone_name and obj.type == 'ARMATURE' and bone_name in obj.pose.bones:
        world = obj.matrix_world @ obj.pose.bones[bone_name].head
    else:
        world = obj.matrix_world.translation
    return arm.matrix_world.inverted_safe() @ world


def _parent_frame(arm, bone, parent_pose=None):
    """Pose-space matrix a bone's basis is applied in (Blender's parent rule,
    core.pose.parent_frame): parent pose @ offset. parent_pose: the parent's
    pose matrix if not its current one."""
    parent = bone.parent
    if parent is None:
        return Matrix(core_pose.parent_frame(np.array(bone.bone.matrix_local)).tolist())
    return Matrix(core_pose.parent_frame(
        np.array(bone.bone.matrix_local), np.array(parent.bone.matrix_local),
        np.array(parent.matrix if parent_pose is None else parent_pose)).tolist())


def _offset(parent, child):
    """child's rest in parent's rest space (core.pose.offset), as a Matrix."""
    return Matrix(core_pose.offset(np.array(parent.bone.matrix_local),
                                   np.array(child.bone.matrix_local)).tolist())


def _about(point, rotation):
    return Matrix.Translation(point) @ rotation @ Matrix.Translation(-point)


def active_chain(arm):
    """The chain selected in the panel's list, or None."""
    s = arm.skinkit
    return s.ik_chains[s.ik_active] if 0 <= s.ik_active < len(s.ik_chains) else None


def chain_error(chain, arm):
    """A message when the chain cannot be solved, else None."""
    bones = arm.pose.bones
    for label, name in (("upper", chain.upper), ("lower", chain.lower)):
        if not name:
            return "IK chain '%s': pick its %s bone" % (chain.name, label)
        if name not in bones:
            return "IK chain '%s': %s bone '%s' is missing" % (chain.name, label, name)
    if bones[chain.lower].parent != bones[chain.upper]:
        return "IK chain '%s': '%s' is not a child of '%s'" % (chain.name, chain.lower, chain.upper)
    if chain.end and chain.end not in bones:
        return "IK chain '%s': end bone '%s' is missing" % (chain.name, chain.end)
    if chain.target is None:
        return "IK chain '%s' has no target" % chain.name
    return None


def solve_chain(chain, arm):
    """Solved (upper basis, lower basis, reached) for the current scene state,
    or raises ValueError with a message."""
    message = chain_error(chain, arm)
    if message:
        raise ValueError(message)
    upper, lower = arm.pose.bones[chain.upper], arm.pose.bones[chain.lower]
    b_up, b_lo = _fk_basis(arm, upper), _fk_basis(arm, lower)
    frame_up = _parent_frame(arm, upper)
    pose_up = frame_up @ b_up
    offset_lo = _offset(upper, lower)
    pose_lo = pose_up @ offset_lo @ b_lo
    root, mid = pose_up.translation.copy(), pose_lo.translation.copy()
    if chain.end and chain.end in arm.pose.bones:
        end_bone = arm.pose.bones[chain.end]
        end_local = lower.bone.matrix_local.inverted() @ end_bone.bone.matrix_local.translation
        end = pose_lo @ end_local
    else:
        end = pose_lo @ Vector((0.0, lower.bone.length, 0.0))
    target = _point(chain.target, chain.target_bone, arm)
    pole = _point(chain.pole, chain.pole_bone, arm)
    if pole is None:  # no pole: keep the FK bend plane
        pole = mid + (mid - (root + end) * 0.5) * 4.0
    new_mid, new_end, info = core_ik.two_bone_ik(
        np.array(root), np.array(mid), np.array(end), np.array(target), np.array(pole),
        soften=chain.soften, max_stretch=chain.max_stretch, weight=chain.weight,
        twist=chain.pole_angle, full=True,
        # The hinge of a straight FK limb: the upper bone's X axis, as
        # Blender's IK bends a straight chain about it.
        bend_axis=np.array(pose_up.col[0][:3]))
    new_mid = Vector(new_mid)
    stretch = float(np.asarray(info["stretch"]).reshape(-1)[0])
    # The solver's armature-space corrections: the upper bone turns about the
    # root by R_root, the lower bone's direction by R_mid (which includes
    # R_root), each carrying the FK hinge onto the solved one, so the bones'
    # roll follows the bend plane smoothly. Stretch: uniform scale on both.
    r_root = Quaternion(np.asarray(info["root_rotation"]).reshape(-1)[:4]).to_matrix().to_4x4()
    r_mid = Quaternion(np.asarray(info["mid_rotation"]).reshape(-1)[:4]).to_matrix().to_4x4()
    scale = Matrix.Scale(stretch, 4) if abs(stretch - 1.0) > 1e-9 else Matrix.Identity(4)
    new_pose_up = _about(root, r_root) @ pose_up @ scale
    new_pose_lo = Matrix.Translation(new_mid) @ r_mid @ Matrix.Translation(-mid) @ pose_lo @ scale
    basis_up = frame_up.inverted() @ new_pose_up
    basis_lo = (new_pose_up @ offset_lo).inverted() @ new_pose_lo
    reached = bool(np.asarray(info["reached"]).reshape(-1)[0])
    return basis_up, basis_lo, reached


def _close(a, b, eps=1e-7):
    return all(abs(a[i][j] - b[i][j]) <= eps for i in range(4) for j in range(4))


status = {}  # (armature name, chain name) -> message or "" when solved


def _solved_pose(arm, written):
    """{bone name: pose matrix} for the written bones and all their
    descendants, from their bases (the depsgraph has not evaluated the
    written pose yet, and must not be asked to from inside a handler).
    Descendants follow the plain parent rule; their constraints are applied
    at Blender's next evaluation."""
    poses = {}
    for pb in arm.pose.bones:  # parents come before children
        parent = pb.parent
        if pb.name in written or (parent is not None and parent.name in poses):
            parent_pose = poses.get(parent.name) if parent is not None else None
            poses[pb.name] = _parent_frame(arm, pb, parent_pose) @ pb.matrix_basis
    return poses


def update_armature(arm):
    """Solves every enabled chain of arm; returns {bone: pose matrix} of the
    bones whose pose changed (empty if nothing was written)."""
    written = set()
    for chain in arm.skinkit.ik_chains:
        key = (arm.name, chain.name)
        if not chain.enabled:
            status.pop(key, None)
            continue
        try:
            basis_up, basis_lo, reached = solve_chain(chain, arm)
        except ValueError as e:
            status[key] = str(e)
            continue
        status[key] = "" if reached else "target out of reach"
        for name, basis in ((chain.upper, basis_up), (chain.lower, basis_lo)):
            pb = arm.pose.bones[name]
            key = (arm.name, name)
            last = _written.get(key)
            if last is not None and _close(last, basis, 1e-9) and _close(pb.matrix_basis, last, 1e-5):
                continue  # already showing this solution
            pb.matrix_basis = basis  # tags the armature for Blender's next evaluation
            _written[key] = basis.copy()
            written.add(name)
    return _solved_pose(arm, written) if written else {}


def update_scene(scene):
    """Solves the chains of every armature in the scene. Returns {armature
    name: {bone name: solved pose matrix}} for what changed, for the skinning
    of this same update."""
    solved = {}
    for obj in scene.objects:
        if obj.type == 'ARMATURE' and len(obj.skinkit.ik_chains):
            poses = update_armature(obj)
            if poses:
                solved[obj.name] = poses
    return solved


# --- bake -------------------------------------------------------------------

def _joint_positions(arm, chain, bases_up, bases_lo, frames_up):
    """World positions (F,5,3) that pin the chain's pose from per-frame bases
    and parent frames: root, mid and end, and a point off each bone's axis
    (half its length along its local X), so that bone roll counts too."""
    upper, lower = arm.pose.bones[chain.upper], arm.pose.bones[chain.lower]
    offset_lo = _offset(upper, lower)
    tip = Vector((0.0, lower.bone.length, 0.0))
    side_up = Vector((0.5 * upper.bone.length, 0.0, 0.0))
    side_lo = Vector((0.5 * lower.bone.length, 0.0, 0.0))
    out = []
    for world, frame, b_up, b_lo in zip(frames_up[1], frames_up[0], bases_up, bases_lo):
        pose_up = frame @ b_up
        pose_lo = pose_up @ offset_lo @ b_lo
        out.append([tuple(world @ pose_up.translation), tuple(world @ pose_lo.translation),
                    tuple(world @ (pose_lo @ tip)), tuple(world @ (pose_up @ side_up)),
                    tuple(world @ (pose_lo @ side_lo))])
    return np.array(out)


def _lerp_basis(a, b, t):
    """Blender's linear key interpolation of a basis: loc, quaternion
    components and scale each linear, the quaternion then normalized."""
    la, ra, sa = a.decompose()
    lb, rb, sb = b.decompose()
    if ra.dot(rb) < 0:
        rb = -rb
    q = ra * (1 - t) + rb * t  # component-wise, as an F-curve does
    q.normalize()
    return Matrix.LocRotScale(la.lerp(lb, t), q, sa.lerp(sb, t))


def sparse_keys(positions, bases_up, bases_lo, arm, chain, frames_up, tolerance):
    """Indices of the frames to keep: a key goes when interpolating its kept
    neighbours reproduces every frame in between within tolerance (world
    joint positions). Greedy, left to right."""
    count = len(bases_up)
    if count <= 2:
        return list(range(count))
    kept = [0]
    i = 1
    while i < count - 1:
        a, b = kept[-1], i + 1
        ok = True
        for f in range(a + 1, b):
            t = (f - a) / (b - a)
            up = _lerp_basis(bases_up[a], bases_up[b], t)
            lo = _lerp_basis(bases_lo[a], bases_lo[b], t)
            got = _joint_positions(arm, chain, [up], [lo], ([frames_up[0][f]], [frames_up[1][f]]))[0]
            if np.linalg.norm(got - positions[f], axis=1).max() > tolerance:
                ok = False
                break
        if not ok:
            kept.append(i)
        i += 1
    kept.append(count - 1)
    return kept


def bake(arm, chain, frame_start, frame_end, tolerance, progress=None):
    """Bakes the chain over the frames to FK keys on its two bones, keeps the
    needed keys only, and turns the chain off. Returns (frames, kept)."""
    scene = bpy.context.scene
    frames = list(range(frame_start, frame_end + 1))
    for name in (chain.upper, chain.lower):
        if arm.pose.bones[name].rotation_mode != 'QUATERNION':
            outside = [kp.co[0] for fc in _bone_fcurves(arm, [name]) if "rotation" in fc.data_path
                       for kp in fc.keyframe_points
                       if not frame_start - 1e-6 <= kp.co[0] <= frame_end + 1e-6]
            if outside:
                raise ValueError("Bake IK writes quaternion keys, but '%s' is animated in %s "
                                 "outside frames %d-%d (frame %g): bake its whole range, or set "
                                 "it to Quaternion first" % (name, arm.pose.bones[name].rotation_mode,
                                                             frame_start, frame_end, outside[0]))
    bases_up, bases_lo, parent_frames, worlds = [], [], [], []
    if progress is not None:
        progress.progress_begin(0, len(frames))
    for i, f in enumerate(frames):
        scene.frame_set(f)  # the handlers solve the chain
        if progress is not None:
            progress.progress_update(i)
        upper, lower = arm.pose.bones[chain.upper], arm.pose.bones[chain.lower]
        bases_up.append(upper.matrix_basis.copy())
        bases_lo.append(lower.matrix_basis.copy())
        parent_frames.append(_parent_frame(arm, upper))
        worlds.append(arm.matrix_world.copy())
    if progress is not None:
        progress.progress_end()
    frames_up = (parent_frames, worlds)
    positions = _joint_positions(arm, chain, bases_up, bases_lo, frames_up)
    kept = sparse_keys(positions, bases_up, bases_lo, arm, chain, frames_up, tolerance)
    chain.enabled = False
    _clear_keys(arm, [chain.upper, chain.lower], frame_start, frame_end)
    for name, bases in ((chain.upper, bases_up), (chain.lower, bases_lo)):
        pb = arm.pose.bones[name]
        pb.rotation_mode = 'QUATERNION'
        previous = None
        for index in kept:
            pb.matrix_basis = bases[index]
            # Keys interpolate quaternion components: keep neighbours in one
            # hemisphere (q and -q are the same rotation, not the same path).
            q = pb.rotation_quaternion.copy()
            if previous is not None and q.dot(previous) < 0:
                q.negate()
                pb.rotation_quaternion = q
            previous = q
            for path in ("location", "rotation_quaternion", "scale"):
                pb.keyframe_insert(path, frame=frames[index], group=name)
    _linear_keys(arm, [chain.upper, chain.lower])
    forget_fk(arm)
    scene.frame_set(frames[0])
    return frames, [frames[i] for i in kept]


def _bone_fcurves(arm, bone_names):
    prefixes = tuple('pose.bones["%s"].' % n for n in bone_names)
    return [fc for fc in (compat.action_fcurves(arm) or []) if fc.data_path.startswith(prefixes)]


def _clear_keys(arm, bone_names, frame_start, frame_end):
    """Removes the bones' keys inside the baked range (the bake replaces them)."""
    for fc in _bone_fcurves(arm, bone_names):
        for kp in reversed(list(fc.keyframe_points)):
            if frame_start - 1e-6 <= kp.co[0] <= frame_end + 1e-6:
                fc.keyframe_points.remove(kp, fast=True)
        fc.update()


def _linear_keys(arm, bone_names):
    for fc in _bone_fcurves(arm, bone_names):
        for kp in fc.keyframe_points:
            kp.interpolation = 'LINEAR'
