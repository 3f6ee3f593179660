# SPDX-License-Identifier: GPL-3.0-or-later
"""The quality orderings the methods exist for, on benchmarks/quality.py's
cylinder: LBS loses the most volume under twist (the candy wrapper), DQS
and COR keep it; COR bulges less than DQS at a bend, and collapses less
than LBS; BLEND at 0.5 lies between LBS and DQS."""

import os
import sys

import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "benchmarks"))
import quality  # noqa: E402


@pytest.mark.parametrize("degrees", [90, 180])
def test_twist_lbs_loses_the_most_volume_dqs_and_cor_keep_it(degrees):
    v = quality.twist_volume(degrees)
    assert v["LBS"] < min(v["DQS"], v["COR"], v["BLEND"]), v
    assert v["LBS"] < 0.95, v
    assert abs(v["DQS"] - 1) < 0.01 and abs(v["COR"] - 1) < 0.01, v
    assert v["LBS"] < v["BLEND"] < v["DQS"], v


def test_bend_cor_bulges_less_than_dqs_and_collapses_less_than_lbs():
    b = quality.bend_radius_change(90)
    bulge = {m: v[0] for m, v in b.items()}
    collapse = {m: v[1] for m, v in b.items()}
    assert bulge["COR"] < bulge["DQS"], b
    assert bulge["DQS"] > 0.05, b  # the DQS bulge is there to be removed
    assert collapse["COR"] < collapse["LBS"], b
    assert bulge["LBS"] < bulge["BLEND"] < bulge["DQS"], b


def test_rest_pose_changes_nothing_in_any_method():
    import numpy as np
    positions, _, out = quality.skin_all(np.eye(4))
    for m, p in out.items():
        np.testing.assert_allclose(p, positions, atol=1e-6, err_msg=m)
