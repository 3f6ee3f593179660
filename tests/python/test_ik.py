# SPDX-License-Identifier: GPL-3.0-or-later
"""skinkit.core.ik in plain Python: two_bone_ik and aim, their properties,
shapes, broadcasting and errors."""

import numpy as np
import pytest

from skinkit.core import ik


def unit(v):
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def quat_rotate(q, v):
    """Rotates (N,3) v by (N,4) w,x,y,z unit quaternions."""
    q = np.asarray(q, dtype=np.float64)
    w, xyz = q[..., :1], q[..., 1:]
    t = 2.0 * np.cross(xyz, v)
    return v + w * t + np.cross(xyz, t)


def quat_mul(a, b):
    aw, ax, ay, az = np.moveaxis(np.asarray(a), -1, 0)
    bw, bx, by, bz = np.moveaxis(np.asarray(b), -1, 0)
    return np.stack([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw], -1)


def random_chains(n, seed=0):
    """n random chains with reachable targets and a pole off the target line."""
    rng = np.random.default_rng(seed)
    root = rng.uniform(-3, 3, (n, 3))
    l1, l2 = rng.uniform(0.1, 2.0, n), rng.uniform(0.1, 2.0, n)
    mid = root + l1[:, None] * unit(rng.normal(size=(n, 3)))
    end = mid + l2[:, None] * unit(rng.normal(size=(n, 3)))
    lo, hi = np.abs(l1 - l2), l1 + l2
    d = lo + (hi - lo) * rng.uniform(0.001, 0.999, n)
    target = root + d[:, None] * unit(rng.normal(size=(n, 3)))
    pole = root + 3.0 * unit(rng.normal(size=(n, 3)))
    return root, mid, end, target, pole, l1, l2


def pole_perpendicular(root, target, pole):
    u = unit(target - root)
    p = pole - root
    return p - np.sum(p * u, axis=-1, keepdims=True) * u


# A leg along -Z, the knee slightly forward (+Y); bones of 0.5025.
HIP, KNEE, ANKLE = np.array([0.0, 0, 1]), np.array([0.0, 0.05, 0.5]), np.array([0.0, 0, 0])
LEG_LENGTH = 2 * np.hypot(0.05, 0.5)


def test_module_exports_the_two_functions():
    assert sorted(ik.__all__) == ["aim", "two_bone_ik"]


def test_random_reachable_targets_are_reached_with_bones_kept_on_the_pole_side():
    root, mid, end, target, pole, l1, l2 = random_chains(10000)
    perp = pole_perpendicular(root, target, pole)
    keep = np.linalg.norm(perp, axis=1) > 1e-3
    root, mid, end, target, pole, l1, l2, perp = (
        a[keep] for a in (root, mid, end, target, pole, l1, l2, perp))
    new_mid, new_end, info = ik.two_bone_ik(root, mid, end, target, pole, full=True)
    length = l1 + l2
    assert np.all(np.linalg.norm(new_end - target, axis=1) <= 1e-9 * length)
    assert info["reached"].all() and info["reached"].dtype == bool
    np.testing.assert_array_equal(info["stretch"], 1.0)
    np.testing.assert_allclose(np.linalg.norm(new_mid - root, axis=1), l1, rtol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(new_end - new_mid, axis=1), l2, rtol=1e-9)
    normal = unit(np.cross(target - root, pole - root))
    assert np.all(np.abs(np.sum((new_mid - root) * normal, axis=1)) <= 1e-9 * length)
    assert np.all(np.sum((new_mid - root) * perp, axis=1) >= -1e-12)
    # Rotations: unit, w >= 0, and they turn the input bones onto the solved ones.
    for q in (info["root_rotation"], info["mid_rotation"]):
        assert q.shape == (len(root), 4)
        np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)
        assert np.all(q[:, 0] >= 0)
    np.testing.assert_allclose(quat_rotate(info["root_rotation"], mid - root), new_mid - root,
                               atol=1e-9)
    np.testing.assert_allclose(quat_rotate(info["mid_rotation"], end - mid), new_end - new_mid,
                               atol=1e-9)


def test_unreachable_target_gives_the_straight_chain_pointing_at_it():
    target = np.array([2.0, 1.0, -1.0])
    new_mid, new_end, info = ik.two_bone_ik(HIP, KNEE, ANKLE, target, [0, 2, 0.5], full=True)
    u = unit(target - HIP)
    np.testing.assert_allclose(new_mid, HIP + LEG_LENGTH / 2 * u, atol=1e-12)
    np.testing.assert_allclose(new_end, HIP + LEG_LENGTH * u, atol=1e-12)
    assert not info["reached"]


def test_soft_ik_is_continuous_monotonic_and_never_straight():
    d = np.linspace(0.5, 2.0, 3001) * LEG_LENGTH
    u = unit([0.3, 0.2, -1.0])
    target = HIP + d[:, None] * u
    soften = 0.2
    _, new_end, info = ik.two_bone_ik(HIP, KNEE, ANKLE, target, [0, 2, 0.5], soften=soften,
                                      full=True)
    reach = np.linalg.norm(new_end - HIP, axis=1)
    steps = np.diff(reach)
    assert np.all(steps > 0)                            # monotonic
    assert np.all(steps <= np.diff(d) + 1e-12)          # continuous (1-Lipschitz)
    assert np.all(reach < LEG_LENGTH)                   # no snap to full extension
    ds = LEG_LENGTH * (1 - soften)
    span = LEG_LENGTH - ds
    expected = np.where(d <= ds, d, ds + span * (1 - np.exp(-(np.maximum(d, ds) - ds) / span)))
    np.testing.assert_allclose(reach, expected, atol=1e-12)
    assert info["reached"][d <= ds].all() and not info["reached"][d > ds + 1e-3].any()
    # soften = 0 is hard IK: the end goes to min(d, L); soft below its
    # region is hard IK to the bit.
    _, hard_end = ik.two_bone_ik(HIP, KNEE, ANKLE, target, [0, 2, 0.5], soften=0.0)
    np.testing.assert_allclose(np.linalg.norm(hard_end - HIP, axis=1),
                               np.minimum(d, LEG_LENGTH), atol=1e-12)
    below = d <= ds
    np.testing.assert_array_equal(hard_end[below], new_end[below])


def test_stretch_reaches_targets_up_to_max_stretch_and_reports_the_ratio():
    f = np.array([0.5, 1.0, 1.25, 1.5, 1.75])
    u = unit([0.5, -0.3, -1.0])
    target = HIP + (f * LEG_LENGTH)[:, None] * u
    new_mid, new_end, info = ik.two_bone_ik(HIP, KNEE, ANKLE, target, [0, 2, 0.5],
                                            max_stretch=1.5, full=True)
    ratio = np.clip(f, 1.0, 1.5)
    np.testing.assert_allclose(info["stretch"], ratio, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(new_mid - HIP, axis=1), ratio * LEG_LENGTH / 2,
                               atol=1e-12)
    inside = f <= 1.5
    np.testing.assert_allclose(new_end[inside], target[inside], atol=1e-12)
    np.testing.assert_array_equal(info["reached"], inside)
    np.testing.assert_allclose(np.linalg.norm(new_end[~inside] - HIP, axis=1), 1.5 * LEG_LENGTH)
    # Stretch and rotations agree with the positions.
    np.testing.assert_allclose(
        info["stretch"][:, None] * quat_rotate(info["root_rotation"], KNEE - HIP), new_mid - HIP,
        atol=1e-12)


def test_weight_zero_is_the_input_pose_and_weights_blend():
    target = np.array([0.4, 0.3, -0.1])
    mid0, end0 = ik.two_bone_ik(HIP, KNEE, ANKLE, target, [0, 2, 0.5], weight=0.0)
    np.testing.assert_array_equal(mid0, KNEE)
    np.testing.assert_array_equal(end0, ANKLE)
    w = np.linspace(0.0, 1.0, 101)
    new_mid, new_end, info = ik.two_bone_ik(HIP, KNEE, ANKLE, target, [0, 2, 0.5], weight=w,
                                            max_stretch=1.3, full=True)
    assert new_end.shape == (101, 3)
    np.testing.assert_allclose(new_end[-1], target, atol=1e-12)
    assert np.all(np.linalg.norm(np.diff(new_end, axis=0), axis=1) < 0.05)   # continuous
    np.testing.assert_allclose(info["stretch"], 1 + w * (info["stretch"][-1] - 1), atol=1e-12)
    angle = 2 * np.arctan2(np.linalg.norm(info["root_rotation"][:, 1:], axis=1),
                           info["root_rotation"][:, 0])
    np.testing.assert_allclose(angle, w * angle[-1], atol=1e-9)
    np.testing.assert_array_equal(info["reached"], w == 1.0)


def test_twist_turns_the_chain_about_the_target_axis():
    target = np.array([0.2, 0.1, 0.2])
    base, _ = ik.two_bone_ik(HIP, KNEE, ANKLE, target, [0, 2, 0.5])
    twisted, end = ik.two_bone_ik(HIP, KNEE, ANKLE, target, [0, 2, 0.5], twist=np.pi / 2)
    u = unit(target - HIP)
    b = base - HIP
    expected = np.dot(b, u) * u + np.cross(u, b)   # b turned +90 degrees about u
    np.testing.assert_allclose(twisted - HIP, expected, atol=1e-12)
    np.testing.assert_allclose(end, target, atol=1e-12)


@pytest.mark.parametrize("case", ["target_at_root", "pole_on_line", "pole_at_root",
                                  "straight_limb", "straight_on_line"])
def test_singular_cases_are_finite_and_deterministic(case):
    root, mid, end, target, pole = HIP, KNEE, ANKLE, np.array([0.1, 0.2, 0.3]), [0, 2, 0.5]
    if case == "target_at_root":
        target = HIP
    elif case == "pole_on_line":
        target, pole = np.array([0, 0, 0.2]), [0, 0, -3.0]
    elif case == "pole_at_root":
        target, pole = np.array([0, 0, 0.2]), HIP
    elif case == "straight_limb":
        mid = np.array([0.0, 0, 0.5])
    elif case == "straight_on_line":
        mid, target, pole = np.array([0.0, 0, 0.5]), np.array([0, 0, 0.2]), [0, 0, -1.0]
    a = ik.two_bone_ik(root, mid, end, target, pole, full=True)
    b = ik.two_bone_ik(root, mid, end, target, pole, full=True)
    for x, y in zip(a[:2], b[:2]):
        assert np.all(np.isfinite(x))
        np.testing.assert_array_equal(x, y)
    for key in ("root_rotation", "mid_rotation", "stretch"):
        assert np.all(np.isfinite(a[2][key]))
        np.testing.assert_array_equal(a[2][key], b[2][key])
    if case in ("pole_on_line", "pole_at_root"):
        assert a[0][1] > 0.1   # the input knee's side (+Y) is kept


def test_shapes_broadcasting_and_dtypes():
    root, mid, end, target, pole, _, _ = random_chains(8, seed=1)
    one = ik.two_bone_ik(root[0], mid[0], end[0], target[0], pole[0])
    assert one[0].shape == (3,) and one[1].shape == (3,) and one[0].dtype == np.float64
    many = ik.two_bone_ik(root, mid, end, target, pole)
    assert many[0].shape == (8, 3)
    np.testing.assert_array_equal(many[0][0], one[0])
    # float32 in: the same as its exact float64 value.
    f32 = ik.two_bone_ik(*(a.astype(np.float32) for a in (root, mid, end, target, pole)))
    f64 = ik.two_bone_ik(*(a.astype(np.float32).astype(np.float64)
                           for a in (root, mid, end, target, pole)))
    np.testing.assert_array_equal(f32[0], f64[0])
    assert f32[0].dtype == np.float64
    # One chain against many targets; a (N,) parameter batches a single chain.
    fan = ik.two_bone_ik(HIP, KNEE, ANKLE, target, [0, 2, 0.5])
    assert fan[1].shape == (8, 3)
    soft = ik.two_bone_ik(HIP, KNEE, ANKLE, [0.3, 0.2, -0.2], [0, 2, 0.5],
                          soften=np.array([0.0, 0.5, 1.0]))
    assert soft[1].shape == (3, 3)
    # Lists and integer tuples are fine.
    ik.two_bone_ik([0, 0, 1], [0, 1, 1], [0, 2, 1], [1, 1, 1], [0, 0, 5])
    # full=True for one chain gives single values.
    _, _, info = ik.two_bone_ik(HIP, KNEE, ANKLE, [0.1, 0.2, 0.3], [0, 2, 0.5], full=True)
    assert info["root_rotation"].shape == (4,) and info["reached"].shape == ()
    # Empty batch.
    empty = ik.two_bone_ik(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3)),
                           np.zeros((0, 3)), np.zeros((0, 3)))
    assert empty[0].shape == (0, 3)


@pytest.mark.parametrize("kwargs, name", [
    (dict(target=np.zeros((2, 2))), "target"),
    (dict(root=np.zeros((2, 3, 1))), "root"),
    (dict(pole=np.zeros((5, 3))), "pole"),                # 5 entries against 4
    (dict(target=[0.0, np.nan, 0.0]), "target"),
    (dict(mid=[np.inf, 0, 0]), "mid"),
    (dict(soften=2.0), "soften"),
    (dict(soften=np.zeros((4, 2))), "soften"),
    (dict(max_stretch=0.5), "max_stretch"),
    (dict(weight=[0, 0.5, 1.5, 1]), "weight"),
    (dict(twist=np.nan), "twist"),
    (dict(mid=HIP), "mid"),                               # zero-length upper bone
    (dict(end=np.tile(KNEE, (4, 1))), "end"),             # zero-length lower bone
    (dict(bend_axis=[np.nan, 0, 0]), "bend_axis"),
    (dict(root=np.array(["a", "b", "c"])), "root"),
])
def test_bad_arguments_raise_value_error_naming_them(kwargs, name):
    args = dict(root=HIP, mid=KNEE, end=ANKLE, target=np.tile([0.1, 0.2, 0.3], (4, 1)),
                pole=[0, 2, 0.5])
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        ik.two_bone_ik(**args)


def test_error_names_the_failing_entry():
    with pytest.raises(ValueError, match=r"weight.*entry 2"):
        ik.two_bone_ik(HIP, KNEE, ANKLE, [0.1, 0.2, 0.3], [0, 2, 0.5], weight=[0, 1, 2, 1])


# --- aim ---------------------------------------------------------------------

def random_rotations(n, rng):
    q = unit(rng.normal(size=(n, 4)))
    return q * np.sign(q[:, :1])


def test_aim_points_forward_at_the_target_with_up_towards_the_pole():
    rng = np.random.default_rng(4)
    n = 5000
    joint = rng.uniform(-3, 3, (n, 3))
    target = joint + rng.uniform(0.1, 3, (n, 1)) * unit(rng.normal(size=(n, 3)))
    rotation = random_rotations(n, rng)
    pole = unit(rng.normal(size=(n, 3)))
    q = ik.aim(joint, target, pole=pole, joint_rotation=rotation)
    assert q.shape == (n, 4)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)
    aimed = quat_mul(q, rotation)
    forward = quat_rotate(aimed, np.tile([0.0, 1, 0], (n, 1)))
    up = quat_rotate(aimed, np.tile([0.0, 0, 1], (n, 1)))
    direction = unit(target - joint)
    np.testing.assert_allclose(forward, direction, atol=1e-12)
    perp = pole_perpendicular(np.zeros(3), direction, pole)
    ok = np.linalg.norm(perp, axis=1) > 1e-3
    normal = unit(np.cross(direction[ok], pole[ok]))
    assert np.all(np.abs(np.sum(up[ok] * normal, axis=1)) <= 1e-12)
    assert np.all(np.sum(up[ok] * perp[ok], axis=1) > 0)


def test_aim_without_rotation_is_the_aimed_rotation_and_offset_ray_hits():
    joint = np.array([1.0, 2.0, 3.0])
    target = np.array([4.0, -1.0, 2.0])
    offset = np.array([0.2, 0.0, 0.1])
    q = ik.aim(joint, target, offset=offset)
    assert q.shape == (4,)
    origin = joint + quat_rotate(q, offset)
    forward = quat_rotate(q, np.array([0.0, 1.0, 0.0]))
    to_target = target - origin
    assert np.linalg.norm(np.cross(forward, to_target)) < 1e-12
    assert np.dot(forward, to_target) > 0


def test_aim_weight_and_singular_cases():
    joint = np.zeros(3)
    q = ik.aim(joint, [1.0, 1.0, 0.0], weight=[0.0, 0.5, 1.0])
    np.testing.assert_array_equal(q[0], [1, 0, 0, 0])
    angle = 2 * np.arctan2(np.linalg.norm(q[:, 1:], axis=1), q[:, 0])
    np.testing.assert_allclose(angle, [0, np.pi / 8, np.pi / 4], atol=1e-12)
    # Target on the joint: identity. Pole along the aim: finite, still aims.
    np.testing.assert_array_equal(ik.aim(joint, joint), [1, 0, 0, 0])
    q = ik.aim(joint, [0, 0, 2.0], pole=[0, 0, 1])
    assert np.all(np.isfinite(q))
    np.testing.assert_allclose(quat_rotate(q, np.array([0.0, 1, 0])), [0, 0, 1], atol=1e-12)
    np.testing.assert_array_equal(q, ik.aim(joint, [0, 0, 2.0], pole=[0, 0, 1]))


@pytest.mark.parametrize("kwargs, name", [
    (dict(up=(0, 2, 0)), "up"),
    (dict(forward=(0, 0, 0)), "forward"),
    (dict(target=[np.nan, 0, 0]), "target"),
    (dict(joint_rotation=[0, 0, 0, 0]), "joint_rotation"),
    (dict(joint_rotation=[1, 0, 0]), "joint_rotation"),
    (dict(weight=-1), "weight"),
    (dict(offset=np.zeros((3, 3))), "offset"),            # 3 entries against 2
])
def test_aim_bad_arguments_raise_value_error_naming_them(kwargs, name):
    args = dict(joint=np.zeros((2, 3)), target=[1.0, 1.0, 0.0])
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        ik.aim(**args)
