# SPDX-License-Identifier: GPL-3.0-or-later
"""skinkit.core's BLEND, COR, tangents, DQS scale modes, runtime settings and
their argument errors, through the built library (no Blender)."""

import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "benchmarks"))
import quality  # noqa: E402
import skinkit.core as sk  # noqa: E402


def bent():
    positions, tris, indices, weights = quality.cylinder(rings=20, segments=12)
    pose = quality.rotation(1.2, (1, 0, 0), (0, 1, 0))
    return positions, tris, indices, weights, np.stack([np.eye(4), pose])


def test_blend_factors_interpolate_lbs_and_dqs_per_vertex():
    p, _, i, w, m = bent()
    f = np.linspace(0, 1, len(p)).astype(np.float32)
    lbs, dqs = sk.lbs(p, m, i, w), sk.dqs(p, m, i, w)
    got = sk.blend(p, m, i, w, f)
    np.testing.assert_allclose(got, (1 - f)[:, None] * lbs + f[:, None] * dqs, atol=1e-5)
    with pytest.raises(ValueError, match="blend_factors"):
        sk.deform("BLEND", p, m, i, w)
    with pytest.raises(ValueError, match="blend_factors"):
        sk.blend(p, m, i, w, f[:-1])


def test_cor_from_triangles_equals_cor_from_its_centers():
    p, t, i, w, m = bent()
    centers, fallback = sk.cor_centers(p, t, i, w)
    assert centers.shape == p.shape and 0 <= fallback < len(p)
    np.testing.assert_allclose(sk.cor(p, m, i, w, triangles=t), sk.cor(p, m, i, w, centers=centers),
                               atol=1e-6)
    # Single-influence vertices (the tube's ends) fall back to their own position.
    single = (w.max(axis=1) >= 1.0)
    np.testing.assert_allclose(centers[single], p[single], atol=1e-6)
    with pytest.raises(ValueError, match="triangles"):
        sk.cor(p, m, i, w)
    with pytest.raises(ValueError, match="triangles"):
        sk.cor_centers(p, np.array([[0, 1, len(p)]]), i, w)


def test_normals_and_tangents_stay_perpendicular_in_every_method():
    p, t, i, w, m = bent()
    n = p.copy()
    n[:, 1] = 0
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-9)
    n[np.linalg.norm(p[:, [0, 2]], axis=1) < 1e-6] = (0, 1, 0)
    tan = np.cross(n, [0.3, 0.5, 0.8])
    tan /= np.linalg.norm(tan, axis=1, keepdims=True)
    for method in ("LBS", "DQS", "BLEND", "COR"):
        _, nn, tt = sk.deform(method, p, m, i, w, rest_normals=n, rest_tangents=tan, triangles=t,
                              blend_factors=np.full(len(p), 0.5, np.float32))
        assert np.abs(np.einsum("ij,ij->i", nn, tt)).max() < 1e-4, method
        np.testing.assert_allclose(np.linalg.norm(tt, axis=1), 1, atol=1e-5)


def test_dqs_scale_modes_agree_without_scale_and_differ_with_it():
    p, _, i, w, m = bent()
    two, piv = (sk.dqs(p, m, i, w, dqs_scale=mode) for mode in ("two_phase", "pivot"))
    np.testing.assert_allclose(two, piv, atol=1e-6)
    scaled = m.copy()
    scaled[1] = scaled[1] @ np.diag([1.5, 0.7, 1.2, 1.0])
    two, piv = (sk.dqs(p, scaled, i, w, dqs_scale=mode) for mode in ("two_phase", "pivot"))
    assert np.abs(two - piv).max() > 1e-3
    # One influence: both give exactly the bone's matrix.
    rigid = (w[:, 1] >= 1.0)
    want = p[rigid] @ scaled[1][:3, :3].T + scaled[1][:3, 3]
    np.testing.assert_allclose(two[rigid], want, atol=1e-5)
    np.testing.assert_allclose(piv[rigid], want, atol=1e-5)
    with pytest.raises(ValueError, match="dqs_scale"):
        sk.dqs(p, m, i, w, dqs_scale="bogus")


def test_configure_threads_and_instruction_set_do_not_change_results():
    p, _, i, w, m = bent()
    want = sk.dqs(p, m, i, w)
    try:
        for isa in ("scalar", None):
            for threads in (1, 2):
                sk.configure(threads=threads, isa=isa)
                info = sk.runtime_info()
                assert info["threads"] == threads
                assert info["isa"] in ("scalar", "avx2", "avx512")
                np.testing.assert_allclose(sk.dqs(p, m, i, w), want, atol=2e-5)
        with pytest.raises(ValueError, match="isa"):
            sk.configure(isa="sse9")
    finally:
        sk.configure()


def test_smooth_pruning_is_continuous_where_hard_pruning_jumps():
    # Three bones, K = 2; the second and third weights swap between two vertices.
    p = np.zeros((2, 3), np.float32)
    m = np.stack([np.eye(4), quality.rotation(1.0, (1, 0, 0), (0, 1, 0)),
                  quality.rotation(-1.0, (0, 0, 1), (0, 1, 0))])
    p[:] = (0.2, 1.5, 0.1)
    i = np.array([[0, 1, 2], [0, 1, 2]])
    e = 1e-4
    w = np.array([[0.5, 0.25 + e, 0.25 - e], [0.5, 0.25 - e, 0.25 + e]], np.float32)
    hard = sk.lbs(p, m, i, w, max_influences=2)
    smooth = sk.lbs(p, m, i, w, max_influences=2, smooth_pruning=True)
    assert np.linalg.norm(hard[0] - hard[1]) > 0.05
    assert np.linalg.norm(smooth[0] - smooth[1]) < 1e-2
