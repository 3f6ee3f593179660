# SPDX-License-Identifier: GPL-3.0-or-later
"""The one-shot functions' bind cache: a repeated call reuses the bind, and
any change to an input, in place or by a new array, is seen."""

import numpy as np

import skinkit.core as sk
from test_core import numpy_lbs, rot_x, rot_z, tube


def posed():
    return np.stack([np.eye(4), rot_x(0.7, (0, 0, 1.0))])


def per_frame(method, pos, mats, idx, wts, **kw):
    bind = np.broadcast_to(np.eye(4), mats.shape)
    with sk.Skin.from_dense(pos, bind, idx, wts) as skin:
        if "factors" in kw:
            skin.set_blend_factors(kw["factors"])
        if "centers" in kw:
            skin.set_centers(kw["centers"])
        return skin.deform(method, mats)


def test_repeated_calls_give_the_per_frame_result_and_reuse_the_bind():
    pos, _, idx, wts = tube()
    mats = posed()
    sk.clear_cache()
    first = sk.lbs(pos, mats, idx, wts)
    cached = sk._cache.skin
    again = sk.lbs(pos, mats, idx, wts)
    assert sk._cache.skin is cached  # the same bound handle
    # New objects with the same values hit as well.
    copy = sk.lbs(pos.copy(), mats, idx.copy(), wts.copy())
    assert sk._cache.skin is cached
    reference = per_frame("LBS", pos, mats, idx, wts)
    np.testing.assert_array_equal(first, reference)
    np.testing.assert_array_equal(again, reference)
    np.testing.assert_array_equal(copy, reference)
    assert first is not again  # every call returns its own array


def test_changes_in_place_are_seen():
    pos, _, idx, wts = tube()
    pos = pos.astype(np.float32)
    idx = idx.astype(np.int32)
    wts = wts.astype(np.float32)
    mats = posed()
    sk.clear_cache()
    sk.lbs(pos, mats, idx, wts)
    pos[5] += 0.5
    np.testing.assert_allclose(sk.lbs(pos, mats, idx, wts), numpy_lbs(pos, mats, idx, wts),
                               atol=1e-5)
    wts[:, :] = wts[:, ::-1].copy()
    np.testing.assert_allclose(sk.lbs(pos, mats, idx, wts), numpy_lbs(pos, mats, idx, wts),
                               atol=1e-5)
    idx[:, :] = 1
    np.testing.assert_allclose(sk.lbs(pos, mats, idx, wts), numpy_lbs(pos, mats, idx, wts),
                               atol=1e-5)
    # A zero's sign is a change too (bits are compared, not values).
    pos[0, 0] = 0.0
    sk.lbs(pos, mats, idx, wts)
    cached = sk._cache.skin
    pos[0, 0] = -0.0
    sk.lbs(pos, mats, idx, wts)
    assert sk._cache.skin is not cached


def test_a_change_anywhere_in_a_large_input_is_seen():
    # Inputs of several of the comparison's 1 MB blocks, compared on two
    # threads: one changed value in the middle or at the very end is seen.
    rng = np.random.default_rng(3)
    v = 400003
    pos = rng.uniform(-1, 1, (v, 3)).astype(np.float32)
    idx = rng.integers(0, 2, (v, 2), dtype=np.int32)
    wts = np.full((v, 2), 0.5, np.float32)
    mats = posed()
    sk.configure(threads=2)
    try:
        sk.clear_cache()
        sk.lbs(pos, mats, idx, wts)
        for array, at in ((pos, (v // 2, 1)), (pos, (v - 1, 2)), (wts, (v - 1, 1)),
                          (idx, (123457, 0))):
            cached = sk._cache.skin
            array[at] = array[at] * 0.5 if array.dtype == np.float32 else 1 - array[at]
            out = sk.lbs(pos, mats, idx, wts)
            assert sk._cache.skin is not cached, (array.dtype, at)
            np.testing.assert_allclose(out, numpy_lbs(pos, mats, idx, wts), atol=1e-5)
        cached = sk._cache.skin
        sk.lbs(pos, mats, idx, wts)
        assert sk._cache.skin is cached
    finally:
        sk.configure(threads=0)
        sk.clear_cache()


def test_blend_factors_and_centers_are_rechecked_on_a_cached_bind():
    pos, _, idx, wts = tube()
    mats = np.stack([rot_z(0.3), rot_x(1.2, (0, 0, 1.0))])
    sk.clear_cache()
    f = np.zeros(len(pos), np.float32)
    np.testing.assert_array_equal(sk.blend(pos, mats, idx, wts, f),
                                  per_frame("BLEND", pos, mats, idx, wts, factors=f))
    f[:] = 1.0  # in place: now DQS everywhere
    np.testing.assert_array_equal(sk.blend(pos, mats, idx, wts, f),
                                  per_frame("DQS", pos, mats, idx, wts))
    c = np.zeros((len(pos), 3), np.float32)
    np.testing.assert_array_equal(sk.cor(pos, mats, idx, wts, centers=c),
                                  per_frame("COR", pos, mats, idx, wts, centers=c))
    c[:] = pos
    np.testing.assert_array_equal(sk.cor(pos, mats, idx, wts, centers=c),
                                  per_frame("COR", pos, mats, idx, wts, centers=c))


def test_clear_cache_releases_the_bind_and_bad_input_leaves_no_cache():
    pos, _, idx, wts = tube()
    mats = posed()
    sk.lbs(pos, mats, idx, wts)
    assert sk._cache is not None
    sk.clear_cache()
    assert sk._cache is None
    bad = np.array(wts)
    bad[3, 0] = np.nan
    try:
        sk.lbs(pos, mats, idx, bad)
        raise AssertionError("NaN weight accepted")
    except ValueError as e:
        assert "bone_weights" in str(e)
    assert sk._cache is None
