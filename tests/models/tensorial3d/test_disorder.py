"""With disorder (p uniform on [0, 1] per grain, the built-in ``tensorial3d`` scene shrunk): the σzz histogram
and its negative fraction.

* Every site is counted once per histogram depth (under + bins + over = realisations × W²), exactly.
* u = σzz/<σzz>_d has mean 1 to rounding (1e-12): on a periodic layer Σ F_t = W²·d·w_g in every
  realisation (force conservation), so the site mean of u is exactly 1.
* Negative σzz appear, as in 2D at p_M = 1 (the paper's "negative forces" of the tensorial
  models), and stay rare: at depth 17 at least 30 of the 64 × 32² sites (the measured fraction is
  about 0.4 %, ~270 sites), at most 2 % of them; ``hist_negative_fraction`` is the under-flow count
  over the total.
"""
import numpy as np
import pytest

import grainstress
from grainstress.scene import builtin_scene


@pytest.fixture(scope="module")
def ds():
    s = builtin_scene("tensorial3d").replace(**{
        "silo.width": 32, "silo.height": 17, "observe.depths": [9, 17], "observe.response.depths": [17],
        "ensemble.realisations": 64, "run.backend": "numpy"})
    return grainstress.run(s).dataset


def test_every_site_counted_and_u_has_mean_one(ds):
    total = ds.hist_under.values + ds.hist_counts.values.sum(axis=1) + ds.hist_over.values
    np.testing.assert_array_equal(total, 64 * 32 * 32)
    np.testing.assert_allclose(ds.hist_u_mean.values, 1.0, rtol=0, atol=1e-12)


def test_negative_vertical_stresses_appear_and_stay_rare(ds):
    under = ds.hist_under.sel(hist_depth=17).item()
    assert 30 <= under <= 0.02 * 64 * 32 * 32, under
    frac = ds.hist_negative_fraction.values
    np.testing.assert_allclose(frac, ds.hist_under.values / (64 * 32 * 32), rtol=1e-15)
