# SPDX-License-Identifier: GPL-3.0-or-later
"""skinkit.core.pose against closed forms: rotations from quaternions, Euler
angles in each of Blender's orders and axis-angle; local matrices; the
parent rule for full inheritance, hinge bones and bones without Local
Location. (tests/blender/test_bake_rigs.py checks the same code against
Blender's own evaluation through the bake.)"""

import numpy as np
import pytest

from skinkit.core import pose


def rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def ry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def m4(rot=np.eye(3), loc=(0, 0, 0)):
    out = np.eye(4)
    out[:3, :3] = rot
    out[:3, 3] = loc
    return out


def test_quaternions_are_normalized_first_and_match_the_axis_rotation():
    a = 0.7
    q = np.array([np.cos(a / 2), 0.0, 0.0, np.sin(a / 2)])
    np.testing.assert_allclose(pose.quaternion_matrices(q), rz(a), atol=1e-12)
    np.testing.assert_allclose(pose.quaternion_matrices(3.0 * q), rz(a), atol=1e-12)
    qx = np.array([np.cos(a / 2), np.sin(a / 2), 0.0, 0.0])
    np.testing.assert_allclose(pose.quaternion_matrices(np.stack([q, qx])),
                               np.stack([rz(a), rx(a)]), atol=1e-12)
    # Blender's normalize_qt makes a zero quaternion (0, 1, 0, 0).
    np.testing.assert_allclose(pose.quaternion_matrices(np.zeros(4)), np.diag([1.0, -1, -1]))


@pytest.mark.parametrize("order", pose.EULER_ORDERS)
def test_euler_angles_turn_about_the_first_axis_of_the_order_first(order):
    e = np.array([0.3, -0.8, 1.1])
    single = {"X": rx(e[0]), "Y": ry(e[1]), "Z": rz(e[2])}
    expected = single[order[2]] @ single[order[1]] @ single[order[0]]
    np.testing.assert_allclose(pose.euler_matrices(e, order), expected, atol=1e-12)
    # A quarter turn about Z alone carries X onto Y, in every order.
    np.testing.assert_allclose(pose.euler_matrices([0, 0, np.pi / 2], order) @ [1, 0, 0],
                               [0, 1, 0], atol=1e-12)
    with pytest.raises(ValueError):
        pose.euler_matrices(e, "XXY")


def test_axis_angle_normalizes_the_axis_and_a_zero_axis_is_no_rotation():
    np.testing.assert_allclose(pose.axis_angle_matrices([0.4, 0, 0, 2.5]), rz(0.4), atol=1e-12)
    np.testing.assert_allclose(pose.axis_angle_matrices([0.4, 0, -3, 0]), ry(-0.4), atol=1e-12)
    np.testing.assert_allclose(pose.axis_angle_matrices([1.0, 0, 0, 0]), np.eye(3))
    np.testing.assert_allclose(pose.rotation_matrices("AXIS_ANGLE", [0.4, 0, 0, 1]),
                               pose.rotation_matrices("ZYX", [0, 0, 0.4]), atol=1e-12)


def test_basis_is_translation_rotation_scale_and_connected_bones_drop_location():
    r = rz(0.5)
    b = pose.basis_matrices([1, 2, 3], r, [2, 3, 4])
    np.testing.assert_allclose(b, m4(r @ np.diag([2, 3, 4]), [1, 2, 3]))
    # A point goes through scale, then rotation, then translation.
    p = np.array([1.0, 1.0, 1.0, 1.0])
    np.testing.assert_allclose((b @ p)[:3], r @ [2, 3, 4] + [1, 2, 3])
    np.testing.assert_allclose(pose.basis_matrices([1, 2, 3], r, [1, 1, 1], connected=True),
                               m4(r))
    frames = pose.basis_matrices(np.zeros((5, 3)), np.broadcast_to(r, (5, 3, 3)), np.ones((5, 3)))
    assert frames.shape == (5, 4, 4)


def chain(**child):
    """Root bone along +Y at the origin, a child whose rest sits 1 up Y and
    is turned a quarter about X (so its own axes differ from its parent's)."""
    return [pose.Bone(m4()), pose.Bone(m4(rx(np.pi / 2), [0, 1, 0]), parent=0, **child)]


def test_full_inheritance_is_parent_pose_after_the_rest_offset():
    bones = chain()
    root_turn = m4(rz(np.pi / 2))
    child_basis = m4(ry(0.3), [0.5, 0, 0])
    out = pose.pose_matrices(bones, np.stack([root_turn, child_basis]))
    np.testing.assert_allclose(out[0], root_turn, atol=1e-12)
    expected = root_turn @ bones[1].rest @ child_basis  # inv(root rest) is the identity
    np.testing.assert_allclose(out[1], expected, atol=1e-12)
    # Its head: the parent turned a quarter about Z carries (0, 1, 0) to (-1, 0, 0), and the
    # child's location (0.5 along its own X, which the rest keeps as the armature's X) too.
    np.testing.assert_allclose(out[1][:3, 3], [-1.0, 0.5, 0.0], atol=1e-12)
    # parent_frame is the same rule as a single matrix.
    np.testing.assert_allclose(pose.parent_frame(bones[1].rest, bones[0].rest, out[0]) @ child_basis,
                               out[1], atol=1e-12)
    np.testing.assert_allclose(pose.parent_frame(bones[0].rest), bones[0].rest)


def test_a_moved_root_rest_is_taken_out_before_the_child_offset():
    rng = np.random.default_rng(4)
    rests = [m4(rz(0.4) @ rx(0.2), [1, 2, 3]), m4(ry(-0.7), [0, 3, 1])]
    bases = np.stack([m4(rx(a), rng.normal(size=3)) for a in (0.3, -1.2)])
    bones = [pose.Bone(rests[0]), pose.Bone(rests[1], parent=0)]
    out = pose.pose_matrices(bones, bases[None])  # a leading frame axis
    np.testing.assert_allclose(out[0, 0], rests[0] @ bases[0], atol=1e-12)
    np.testing.assert_allclose(out[0, 1], rests[0] @ bases[0] @ np.linalg.inv(rests[0]) @ rests[1]
                               @ bases[1], atol=1e-12)


def test_a_hinge_bone_keeps_its_rest_orientation_while_its_head_follows():
    bones = chain(inherit_rotation=False)
    root = m4(rz(np.pi / 2) @ np.diag([2.0, 2.0, 2.0]))
    out = pose.pose_matrices(bones, np.stack([root, np.eye(4)]))
    # The head follows the posed parent: (0, 1, 0) turned and scaled to (-2, 0, 0) ...
    np.testing.assert_allclose(out[1][:3, 3], [-2, 0, 0], atol=1e-12)
    # ... the axes keep the child's rest orientation, scaled by the parent's scale (FULL).
    np.testing.assert_allclose(out[1][:3, :3], 2.0 * rx(np.pi / 2), atol=1e-12)
    for mode, factor in (("NONE", 1.0), ("NONE_LEGACY", 1.0), ("AVERAGE", 2.0)):
        out = pose.pose_matrices(chain(inherit_rotation=False, inherit_scale=mode),
                                 np.stack([root, np.eye(4)]))
        np.testing.assert_allclose(out[1][:3, :3], factor * rx(np.pi / 2), atol=1e-12, err_msg=mode)
        np.testing.assert_allclose(out[1][:3, 3], [-2, 0, 0], atol=1e-12, err_msg=mode)
    # Non-uniform parent scale, hinge, AVERAGE: the cube root of the volume.
    out = pose.pose_matrices(chain(inherit_rotation=False, inherit_scale="AVERAGE"),
                             np.stack([m4(np.diag([1.0, 8.0, 1.0])), np.eye(4)]))
    np.testing.assert_allclose(out[1][:3, :3], 2.0 * rx(np.pi / 2), atol=1e-12)


def test_without_local_location_the_location_moves_along_the_parents_axes():
    bones = chain(local_location=False)
    root = m4(rz(np.pi / 2))
    move = m4(loc=[0, 0, 1])  # 1 along Z
    out = pose.pose_matrices(bones, np.stack([root, move]))
    # With Local Location the child's Z (its rest turns Z onto -Y ... then the root's quarter
    # about Z) would be used; without it, the parent's posed Z: still +Z.
    np.testing.assert_allclose(out[1][:3, 3], [-1, 0, 1], atol=1e-12)
    local = pose.pose_matrices(chain(), np.stack([root, move]))
    np.testing.assert_allclose(local[1][:3, 3], [-1, 0, 0] + rz(np.pi / 2) @ rx(np.pi / 2) @ [0, 0, 1],
                               atol=1e-12)
    np.testing.assert_allclose(out[1][:3, :3], local[1][:3, :3], atol=1e-12)  # rotation unchanged
    root_only = pose.pose_matrices([pose.Bone(m4(rx(np.pi / 2), [0, 0, 5]), local_location=False)],
                                   np.stack([move]))
    np.testing.assert_allclose(root_only[0][:3, 3], [0, 0, 6], atol=1e-12)


def test_unsupported_options_and_bad_order_are_refused():
    assert pose.supported(True, "FULL") and pose.supported(False, "AVERAGE")
    assert not pose.supported(True, "NONE") and not pose.supported(False, "ALIGNED")
    with pytest.raises(ValueError):
        pose.pose_matrices(chain(inherit_scale="ALIGNED"), np.stack([np.eye(4)] * 2))
    with pytest.raises(ValueError):
        pose.pose_matrices([pose.Bone(np.eye(4), parent=0)], np.eye(4)[None])
