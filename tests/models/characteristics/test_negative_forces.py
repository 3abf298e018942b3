"""Negative vertical forces in the characteristics network (section ``numerics``).

"There is a nonzero probability of observing negative weights which is ...
a structural property of the wave equation with randomness", and with the
restart scheme "the total probability of negative forces is reduced when t_D
is smaller".  Here Δ = 0.15, a 400a-wide silo, depth 100a (200
generations), the fraction pooled over the last 20 generations of 8
realisations.

Reference values (8 seeds, mean ± standard deviation of one run), t_D = 2a,
5a, 10a, never: 0.0090 ± 0.0007, 0.0308 ± 0.0011, 0.0606 ± 0.0011,
0.2011 ± 0.0038.  The test asserts each within 5 standard deviations and
the ordering; without disorder there is none at all.
"""
import numpy as np
import pytest

import grainstress

from tests.helpers.characteristics import cscene

H, W = 200, 400
MEASURED = {2.0: (0.0090, 0.0007), 5.0: (0.0308, 0.0011), 10.0: (0.0606, 0.0011), None: (0.2011, 0.0038)}


def negative_fraction(delta, restart_depth, seed=1):
    s = cscene(delta, 1.0, restart_depth, silo={"width": W, "height": H}, ensemble={"realisations": 8, "seed": seed},
               observe={"depths": list(range(H - 19, H + 1)), "histogram": {"bins": 50, "u_max": 5.0}})
    ds = grainstress.run(s).dataset
    return float(ds.hist_under.sum() / (ds.hist_counts.sum() + ds.hist_over.sum() + ds.hist_under.sum()))


def test_negative_forces_appear_with_disorder_and_fewer_for_shorter_restarts():
    got = {tD: negative_fraction(0.15, tD) for tD in MEASURED}
    for tD, (mean, sd) in MEASURED.items():
        assert abs(got[tD] - mean) <= 5 * sd, (tD, got[tD])
    fr = [got[tD] for tD in MEASURED]
    assert fr[0] > 0 and all(a < b for a, b in zip(fr, fr[1:]))


@pytest.mark.parametrize("restart_depth", [None, 5.0])
def test_no_negative_forces_without_disorder(restart_depth):
    assert negative_fraction(0.0, restart_depth) == 0.0


def test_positive_histogram_is_normalised_over_the_positive_forces():
    s = cscene(0.15, 1.0, None, silo={"width": W, "height": H}, ensemble={"realisations": 4},
               observe={"depths": [H], "histogram": {"bins": 50, "u_max": 8.0}})
    ds = grainstress.run(s).dataset
    neg = float(ds.hist_negative_fraction.sel(hist_depth=H))
    pos = ds.hist_positive_density.sel(hist_depth=H).values
    du = 8.0 / 50
    total = float(ds.hist_counts.sum() + ds.hist_over.sum() + ds.hist_under.sum())
    over = float(ds.hist_over.sum()) / (total * (1 - neg))
    assert 0.1 < neg < 0.4                                       # measured 0.20
    np.testing.assert_allclose(pos.sum() * du + over, 1.0, rtol=1e-12)
    np.testing.assert_allclose(ds.hist_density.sel(hist_depth=H).values, pos * (1 - neg), rtol=1e-12)
