# SPDX-License-Identifier: GPL-3.0-or-later
"""Hostile arrays at the Python gateway: misaligned, strided, read-only,
short, wrongly typed or non-finite arrays are copied where they are inputs
and refused (ValueError naming the argument) where they are outputs; nothing
unchecked reaches the native library. The C side of the same contract is
fuzzed (tests/fuzz)."""

import numpy as np
import pytest

import skinkit.core as sk
from skinkit import native
from skinkit.core import psd

from test_core import rot_x, tube


def misaligned(a):
    """A copy of a whose data starts one byte past an aligned address."""
    a = np.ascontiguousarray(a)
    raw = np.zeros(a.nbytes + 1, dtype=np.uint8)
    view = raw[1:].view(a.dtype).reshape(a.shape)
    view[...] = a
    assert not view.flags.aligned
    return view


def strided(a):
    """The same values, not contiguous (every other row of a twice-as-long array)."""
    big = np.repeat(np.ascontiguousarray(a)[:, None], 2, axis=1).reshape((-1,) + a.shape[1:])
    view = big[::2]
    assert not view.flags.c_contiguous
    return view


def setup():
    pos, nrm, idx, wts = tube()
    bind = np.stack([np.eye(4), np.eye(4)])
    pose = np.stack([np.eye(4), rot_x(0.8, pivot=(0, 0, 1.0))])
    return pos.astype(np.float32), nrm.astype(np.float32), idx.astype(np.int32), wts.astype(np.float32), bind, pose


def read_only(a):
    """A read-only copy of a (the gateway then passes it by its address
    instead of over its buffer)."""
    b = np.array(a, copy=True)
    b.flags.writeable = False
    return b


@pytest.mark.parametrize("make", [misaligned, strided, read_only])
def test_misaligned_and_strided_inputs_give_the_aligned_result(make):
    pos, nrm, idx, wts, bind, pose = setup()
    expected = sk.dqs(pos, pose, idx, wts)
    got = sk.dqs(make(pos), make(pose), make(idx), make(wts))
    np.testing.assert_array_equal(got, expected)
    with sk.Skin.from_dense(make(pos), make(bind), make(idx), make(wts)) as skin:
        np.testing.assert_array_equal(skin.deform("DQS", make(pose)), expected)
        shape = pos * np.float32(1.1)
        np.testing.assert_array_equal(skin.deform("LBS", pose, rest_positions=make(shape)),
                                      skin.deform("LBS", pose, rest_positions=shape))


@pytest.mark.parametrize("bad, needle", [
    (lambda n: np.empty((n - 1, 3), np.float32), "out"),             # short
    (lambda n: np.empty((n, 3), np.float64), "out"),                 # wrong dtype
    (lambda n: misaligned(np.empty((n, 3), np.float32)), "out"),     # misaligned
    (lambda n: strided(np.empty((n, 3), np.float32)), "out"),        # not contiguous
    (lambda n: np.empty((n, 3), np.float32)[:, :].T.copy().T, "out"),  # Fortran order
    (lambda n: _read_only(np.empty((n, 3), np.float32)), "out"),     # read-only
    (lambda n: [[0.0, 0.0, 0.0]] * n, "out"),                        # not an array
])
def test_bad_output_buffers_are_refused_and_left_alone(bad, needle):
    pos, _, idx, wts, bind, pose = setup()
    out = bad(len(pos))
    before = np.array(out, copy=True)
    with sk.Skin.from_dense(pos, bind, idx, wts) as skin:
        with pytest.raises(ValueError, match=needle):
            skin.deform("LBS", pose, out=out)
        # The handle is still good after the refusal.
        np.testing.assert_array_equal(skin.deform("LBS", pose), sk.lbs(pos, pose, idx, wts))
    np.testing.assert_array_equal(np.asarray(out), before)


def _read_only(a):
    a.flags.writeable = False
    return a


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_non_finite_bind_input_is_refused_and_a_frame_shape_stays_contained(value):
    pos, _, idx, wts, bind, pose = setup()
    bad_pos = pos.copy()
    bad_pos[3, 1] = value
    with pytest.raises(ValueError, match="rest_positions"):
        sk.Skin.from_dense(bad_pos, bind, idx, wts)
    bad_bind = bind.copy()
    bad_bind[0, 1, 1] = value
    with pytest.raises(ValueError, match="bind_matrices"):
        sk.Skin.from_dense(pos, bad_bind, idx, wts)
    # A frame's shape (shape keys) is not scanned per frame, as Blender's own
    # modifier does not: a bad coordinate spoils its own vertex and no other.
    with sk.Skin.from_dense(pos, bind, idx, wts) as skin:
        skin.set_blend_factors(np.full(len(pos), 0.5, np.float32))
        for method in ("LBS", "DQS", "BLEND", "COR"):
            if method == "COR":
                skin.compute_centers(np.array([[0, 1, 9], [1, 9, 10]], np.int32))
            clean = skin.deform(method, pose)
            got = skin.deform(method, pose, rest_positions=bad_pos)
            others = np.arange(len(pos)) != 3
            np.testing.assert_array_equal(got[others], clean[others])
            assert not np.isfinite(got[3]).all()


def test_short_and_mismatched_inputs_are_refused():
    pos, nrm, idx, wts, bind, pose = setup()
    with sk.Skin.from_dense(pos, bind, idx, wts) as skin:
        with pytest.raises(ValueError, match="rest_positions"):
            skin.deform("LBS", pose, rest_positions=pos[:-1])
        with pytest.raises(ValueError, match="pose_matrices"):
            skin.deform("LBS", pose[:1])
        with pytest.raises(ValueError):
            skin.set_blend_factors(np.zeros(len(pos) - 1, np.float32))
        with pytest.raises(ValueError):
            skin.set_centers(np.zeros((len(pos) + 1, 3), np.float32))
        with pytest.raises(ValueError, match="triangles"):
            skin.compute_centers(np.array([[0, 1, len(pos)]], np.int32))
    with pytest.raises(ValueError, match="bone_weights"):
        sk.lbs(pos, pose, idx, wts[:-1])


def test_correctives_apply_refuses_short_buffers():
    deltas = np.zeros((2, 10, 3), np.float32)
    base = np.zeros((10, 3), np.float32)
    with pytest.raises(ValueError, match="weights"):
        psd.apply(deltas, [1.0], base)
    with pytest.raises(ValueError, match="base"):
        psd.apply(deltas, [1.0, 0.5], base[:9])
    with pytest.raises(ValueError, match="out"):
        psd.apply(deltas, [1.0, 0.5], base, out=np.empty((9, 3), np.float32))
    deltas[1] = 1.0
    np.testing.assert_array_equal(psd.apply(misaligned(deltas), [1.0, 0.5], misaligned(base)),
                                  np.full((10, 3), 0.5, np.float32))


def test_automatic_weights_refuse_bad_triangles_and_degenerate_input():
    pos, _, _, _, _, _ = setup()
    heads = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]], np.float32)
    tails = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 2.0]], np.float32)
    with pytest.raises(ValueError, match="triangles"):
        sk.auto_weights(pos, np.array([[0, 1, len(pos)]]), heads, tails)
    with pytest.raises(ValueError, match="triangles"):
        sk.auto_weights(pos, np.array([[0, -1, 2]]), heads, tails)
    nan_pos = pos.copy()
    nan_pos[0] = np.nan
    with pytest.raises(ValueError, match="positions"):
        sk.auto_weights(nan_pos, np.array([[0, 1, 2]]), heads, tails)
    # The bones' hierarchy: one parent a bone, in range and without cycles.
    tris = np.array([[0, 1, 2]])
    with pytest.raises(ValueError, match="bone_parents"):
        sk.auto_weights(pos, tris, heads, tails, bone_parents=[-1, 0, 1])
    for bad in ([-1, 2], [1, 0], [-2, 0]):
        with pytest.raises(ValueError, match="bone_parents"):
            sk.auto_weights(pos, tris, heads, tails, bone_parents=bad)


def test_the_boundary_refuses_an_unpacked_array():
    # A code path that forgot to pack would hand over the wrong bytes; the
    # pointer converter refuses instead.
    with pytest.raises(TypeError, match="unpacked"):
        native.f32(np.zeros(3, np.float64))
    with pytest.raises(TypeError, match="unpacked"):
        native.f32(misaligned(np.zeros(3, np.float32)))
    with pytest.raises(TypeError, match="unpacked"):
        native.i32([1, 2, 3])
    assert native.f32(None) is None
