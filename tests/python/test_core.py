# SPDX-License-Identifier: GPL-3.0-or-later
"""skinkit.core in plain Python: the numeric API's contract."""

import subprocess
import sys

import numpy as np
import pytest

import skinkit.core as sk
from conftest import ADDONS


def rot_z(angle, pivot=(0.0, 0.0, 0.0)):
    c, s = np.cos(angle), np.sin(angle)
    m = np.eye(4)
    m[:2, :2] = [[c, -s], [s, c]]
    p = np.asarray(pivot)
    m[:3, 3] = p - m[:3, :3] @ p
    return m


def rot_x(angle, pivot=(0.0, 0.0, 0.0)):
    c, s = np.cos(angle), np.sin(angle)
    m = np.eye(4)
    m[1:3, 1:3] = [[c, -s], [s, c]]
    p = np.asarray(pivot)
    m[:3, 3] = p - m[:3, :3] @ p
    return m


def tube(rings=11, segments=8, radius=0.25):
    z = np.linspace(0.0, 2.0, rings)
    a = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)
    zz, aa = np.meshgrid(z, a, indexing="ij")
    pos = np.stack([radius * np.cos(aa), radius * np.sin(aa), zz], -1).reshape(-1, 3)
    nrm = np.stack([np.cos(aa), np.sin(aa), 0 * aa], -1).reshape(-1, 3)
    u = np.clip((pos[:, 2] - 0.7) / 0.6, 0, 1)
    w1 = u * u * (3 - 2 * u)
    idx = np.tile([0, 1], (len(pos), 1))
    wts = np.stack([1 - w1, w1], -1)
    return pos, nrm, idx, wts


def numpy_lbs(pos, mats, idx, wts):
    homo = np.c_[pos, np.ones(len(pos))]
    per_bone = np.einsum("bij,vj->vbi", mats, homo)[..., :3]
    picked = per_bone[np.arange(len(pos))[:, None], idx]
    w = wts / wts.sum(1, keepdims=True)
    return (w[..., None] * picked).sum(1)


def test_import_does_not_need_bpy():
    code = ("import sys; sys.path.insert(0, %r); import skinkit.core; "
            "assert 'bpy' not in sys.modules; print('ok')" % ADDONS)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_lbs_matches_numpy_and_returns_float32(dtype):
    pos, _, idx, wts = tube()
    mats = np.stack([rot_x(0.2), rot_x(1.1, pivot=(0, 0, 1.0))])
    out = sk.lbs(pos.astype(dtype), mats.astype(dtype), idx, wts.astype(dtype))
    assert out.dtype == np.float32 and out.shape == pos.shape
    np.testing.assert_allclose(out, numpy_lbs(pos, mats, idx, wts), atol=2e-6)


def test_identity_pose_gives_rest_for_both_methods():
    pos, nrm, idx, wts = tube()
    mats = np.stack([np.eye(4), np.eye(4)])
    for fn in (sk.lbs, sk.dqs):
        p, n = fn(pos, mats, idx, wts, rest_normals=nrm)
        np.testing.assert_allclose(p, pos, atol=1e-6)
        np.testing.assert_allclose(n, nrm, atol=1e-6)


def test_dqs_keeps_radius_under_twist_lbs_does_not():
    pos, _, idx, wts = tube(rings=21, segments=16)
    mats = np.stack([np.eye(4), rot_z(np.radians(160))])
    d = sk.dqs(pos, mats, idx, wts)
    l = sk.lbs(pos, mats, idx, wts)
    r0 = np.linalg.norm(pos[:, :2], axis=1)
    np.testing.assert_allclose(np.linalg.norm(d[:, :2], axis=1), r0, atol=1e-5)
    assert np.linalg.norm(l[:, :2], axis=1).min() < 0.2 * 0.25


def test_skin_handle_reuse_offsets_and_out_buffer():
    pos, _, idx, wts = tube()
    bind = np.stack([np.eye(4), np.eye(4)])
    pose = np.stack([np.eye(4), rot_x(0.8, pivot=(0, 0, 1.0))])
    with sk.Skin.from_dense(pos, bind, idx, wts) as skin:
        assert skin.influences_per_vertex == 2
        out = np.empty((len(pos), 3), np.float32)
        got = skin.deform("DQS", pose, out=out)
        assert got is out
        off = skin.deform("DQS", pose, offsets=True)
        np.testing.assert_allclose(off, out - pos, atol=1e-6)
    with pytest.raises(ValueError, match="closed"):
        skin.deform("LBS", pose)


def test_csr_influences_any_count_and_pruning():
    pos = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    bind = np.stack([np.eye(4)] * 3)
    offsets = np.array([0, 3, 4])
    bones = np.array([0, 1, 2, 2])
    weights = np.array([0.5, 0.3, 0.2, 1.0])
    skin = sk.Skin(pos, bind, offsets, bones, weights, max_influences=2)
    assert (skin.influences_per_vertex, skin.pruned_vertices) == (2, 1)
    t = np.eye(4)
    t[0, 3] = 1.0
    # Bone 2 (dropped from vertex 0) moves; vertex 0 keeps bones 0 and 1 only.
    out = skin.deform("LBS", np.stack([np.eye(4), np.eye(4), t]))
    np.testing.assert_allclose(out, [[0, 0, 0], [2, 0, 0]], atol=1e-6)


def test_local_to_model_and_skinning_matrices():
    parents = np.array([-1, 0, 1])
    local = np.stack([rot_z(0.3), rot_x(0.5), np.eye(4)])
    local[1:, 1, 3] = 1.0
    model = sk.local_to_model(parents, local)
    np.testing.assert_allclose(model[2], local[0] @ local[1] @ local[2], atol=1e-12)
    s = sk.skinning_matrices(model, model)
    np.testing.assert_allclose(s, np.broadcast_to(np.eye(4), s.shape), atol=1e-12)


@pytest.mark.parametrize("kwargs, needle", [
    (dict(rest_positions=np.zeros((4, 2))), "rest_positions"),
    (dict(rest_positions=np.zeros((4, 3), dtype=np.int64)), "rest_positions"),
    (dict(skinning_matrices=np.zeros((2, 3, 4))), "skinning_matrices"),
    (dict(bone_indices=np.zeros((4, 2), dtype=np.float32)), "bone_indices"),
    (dict(bone_indices=np.array([[0, 0], [0, 5], [0, 0], [0, 0]])), "bone_indices"),
    (dict(bone_indices=np.array([[0, 0], [0, -1], [0, 0], [0, 0]])), "bone_indices"),
    (dict(bone_weights=np.ones((4, 3))), "bone_weights"),
    (dict(bone_weights=np.array([[1, 0], [np.nan, 0], [1, 0], [1, 0]])), "bone_weights"),
    (dict(bone_weights=np.array([[1, 0], [-1, 0], [1, 0], [1, 0]])), "bone_weights"),
])
def test_bad_arguments_raise_value_error_naming_them(kwargs, needle):
    args = dict(rest_positions=np.zeros((4, 3)), skinning_matrices=np.stack([np.eye(4)] * 2),
                bone_indices=np.zeros((4, 2), dtype=np.int32), bone_weights=np.ones((4, 2)))
    args.update(kwargs)
    with pytest.raises(ValueError, match=needle):
        sk.lbs(**args)


def test_unknown_method_and_bad_pose_count():
    pos, _, idx, wts = tube()
    with pytest.raises(ValueError, match="method"):
        sk.deform("XYZ", pos, np.stack([np.eye(4)] * 2), idx, wts)
    with sk.Skin.from_dense(pos, np.stack([np.eye(4)] * 2), idx, wts) as skin:
        with pytest.raises(ValueError, match="pose_matrices"):
            skin.deform("LBS", np.stack([np.eye(4)] * 3))
        bad = np.stack([np.eye(4)] * 2)
        bad[1, 0, 3] = np.inf
        with pytest.raises(ValueError, match="pose_matrices"):
            skin.deform("DQS", bad)


def test_volume_of_a_unit_cube_and_closedness():
    from skinkit.core import measure
    pos = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)
    # 12 outward triangles of the cube with corners indexed x*4 + y*2 + z.
    tris = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                     [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])
    assert measure.is_closed(tris)
    assert abs(measure.volume(pos, tris) - 1.0) < 1e-12
    assert abs(measure.volume(pos * 2.0, tris) - 8.0) < 1e-12
    assert not measure.is_closed(tris[:-1])


def test_pc2_round_trip(tmp_path):
    from skinkit.core import point_cache
    frames = np.random.default_rng(1).normal(size=(5, 7, 3)).astype(np.float32)
    path = str(tmp_path / "x.pc2")
    with point_cache.PC2Writer(path, 7, start_frame=3) as w:
        for f in frames:
            w.write(f)
    back, (start, rate) = point_cache.read_pc2(path)
    assert (start, rate) == (3.0, 1.0)
    np.testing.assert_array_equal(back, frames)
    with point_cache.PC2Writer(str(tmp_path / "y.pc2"), 7, 1) as w:
        with pytest.raises(ValueError, match="positions"):
            w.write(np.zeros((6, 3)))


def test_zero_influences_per_vertex_leaves_every_vertex_at_rest():
    pos = np.random.default_rng(3).normal(size=(5, 3))
    out = sk.lbs(pos, np.stack([np.eye(4) * 2.0]), np.zeros((5, 0), np.int32), np.zeros((5, 0)))
    np.testing.assert_allclose(out, pos, atol=1e-6)


def test_rest_positions_may_not_alias_the_output():
    pos, _, idx, wts = tube()
    with sk.Skin.from_dense(pos, np.stack([np.eye(4)] * 2), idx, wts) as skin:
        buf = pos.astype(np.float32)
        with pytest.raises(ValueError, match="rest_positions"):
            skin.deform("LBS", np.stack([np.eye(4)] * 2), out=buf, rest_positions=buf)


def branching_tube():
    """A tube along z around a chain of eight short bones, with two side
    bones off the fourth: heat reaches more than four bones at most vertices."""
    z = np.linspace(0.0, 2.0, 41)
    a = np.linspace(0.0, 2 * np.pi, 12, endpoint=False)
    zz, aa = np.meshgrid(z, a, indexing="ij")
    pos = np.stack([0.3 * np.cos(aa) + 0.01 * zz * zz, 0.3 * np.sin(aa), zz], -1).reshape(-1, 3)
    tris = []
    for i in range(len(z) - 1):
        for j in range(len(a)):
            p0, p1 = i * len(a) + j, i * len(a) + (j + 1) % len(a)
            tris += [[p0, p1, p1 + len(a)], [p0, p1 + len(a), p0 + len(a)]]
    heads = [[0.0, 0.0, 0.25 * b] for b in range(8)] + [[0.0, 0.0, 0.8], [0.0, 0.0, 0.8]]
    tails = [[0.0, 0.0, 0.25 * (b + 1)] for b in range(8)] + [[0.2, 0.0, 0.9], [-0.2, 0.05, 0.9]]
    parents = [-1, 0, 1, 2, 3, 4, 5, 6, 3, 3]
    return (pos.astype(np.float32), np.array(tris, np.int32), np.array(heads, np.float32),
            np.array(tails, np.float32), np.array(parents, np.int32))


def test_prune_weights_follows_the_solvers_rule():
    # The X Mirror's re-pruning (weights edited after the solve) and the
    # solver's own pruning to four: the same bones and weights, from the
    # unpruned solve.
    pos, tris, heads, tails, parents = branching_tube()
    nb = len(heads)
    full_i, full_w, _ = sk.auto_weights(pos, tris, heads, tails, max_influences=nb)
    dense = np.zeros((len(pos), nb))
    # Summed, not assigned: unused slots repeat the heaviest bone with weight 0.
    np.add.at(dense, (np.arange(len(pos))[:, None], full_i), full_w)
    assert ((dense > 1e-6).sum(1) > 4).sum() > 50  # the pruning has work to do
    native_i, native_w, _ = sk.auto_weights(pos, tris, heads, tails, 4, bone_parents=parents)
    ours_i, ours_w = sk.prune_weights(dense, 4, pos, heads, parents)
    assert ours_i.shape == native_i.shape and ours_w.dtype == np.float32
    used = native_w > 0
    np.testing.assert_array_equal(np.where(used, ours_i, -1), np.where(used, native_i, -1))
    np.testing.assert_allclose(ours_w, native_w, atol=2e-6)
    np.testing.assert_allclose(ours_w.sum(1), 1.0, atol=1e-6)
    # Without the hierarchy the kept weights are scaled up instead: not the same.
    plain_i, plain_w = sk.prune_weights(dense, 4)
    assert np.abs(plain_w - native_w).max() > 0.01


def test_prune_weights_moves_a_pruned_weight_along_the_hierarchy():
    # Bones 0 <- 1 <- 2 and 0 <- 3; one vertex with weights on all four, two kept
    # (1 and 2). Bone 3's weight goes to 1 (path 3, 1 against 3, 1, 2), then
    # bone 0's to 1 as well (path 1 against 1, 2).
    heads = np.array([[0, 0, 0], [0, 0, 1], [0, 0, 2], [1, 0, 0]], np.float64)
    dense = np.array([[0.1, 0.4, 0.3, 0.2]])
    idx, w = sk.prune_weights(dense, 2, [[0.2, 0.1, 1.5]], heads, [-1, 0, 1, 0])
    np.testing.assert_array_equal(idx, [[1, 2]])
    np.testing.assert_allclose(w, [[0.7, 0.3]], rtol=1e-6)
    idx, w = sk.prune_weights(dense, 2)
    np.testing.assert_allclose(w, [[0.4 / 0.7, 0.3 / 0.7]], rtol=1e-6)
    for bad in ([-1, 0, 1, 5], [1, 0, 1, 0], [-1, 3, 1, 1]):
        with pytest.raises(ValueError, match="bone_parents"):
            sk.prune_weights(dense, 2, [[0.2, 0.1, 1.5]], heads, bad)
