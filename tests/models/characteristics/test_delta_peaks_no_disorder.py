"""Without disorder the response of the network is two δ peaks at x = ±c0·t (eq. ``G0vectreal``), exactly.

Section ``numerics``: "there is strictly no diffusion in the absence of
disorder, i.e. the Green function is exactly given by the sum of two
δ-peaks".  With Δ = 0 every point keeps c = c0, the children sit half a
spacing to the right of their left parent and a/(2c0) deeper, so generation
n is the regular lattice x = i + n/2 at depth t = n·a/(2c0); a unit vertical
force splits into T_R = T_L = ½ that stay on their characteristics,
x = ±n/2 = ±c0·t.  The shear response is R_s = ±c0/2 on the two rays
(F_x = c·T_R - c·T_L).  A restart changes nothing: the points are already on
the lattice (f = 0, the whole force goes to one site).

Tolerances: the peaks are 0.5 and c0·0.5 produced by exact halvings, so
R is compared bit for bit; R_s and the depths (a/(2c0) accumulated n times)
to float64 rounding, 1e-15 relative (1e-13 for depths, n <= 60 additions).
"""
import numpy as np
import pytest

import grainstress
from grainstress.observables.layout import response_x

from tests.helpers.characteristics import cscene

W, H, SRC = 64, 61, 30
DEPTHS = (1, 2, 3, 12, H)


def response(c0, restart_depth=None, precision="float64"):
    s = cscene(0.0, c0, restart_depth, silo={"width": W, "height": H},
               observe={"response": {"depths": list(DEPTHS), "source": SRC, "samples": 1}},
               ensemble={"realisations": 3}, run={"backend": "numpy", "precision": precision})
    return grainstress.run(s)


@pytest.mark.parametrize("c0,restart", [(1.0, None), (0.6, None), (2.5, None), (1.0, 5.0), (0.6, 3.0)],
                         ids=["c0=1", "c0=0.6", "c0=2.5", "c0=1-restart", "c0=0.6-restart"])
def test_response_is_two_delta_peaks_at_plus_minus_c0_t(c0, restart):
    res = response(c0, restart)
    ds, plan = res.dataset, res.plan
    for d in DEPTHS:
        n = d - 1
        t = n * 0.5 / c0                                     # depth of generation n, a = 1
        x = response_x(plan, d)                              # column centres relative to the source
        R = ds.response_mean.sel(response_depth=d).values
        Rs = ds.response_shear_mean.sel(response_depth=d).values
        expect = np.zeros(W)
        shear = np.zeros(W)
        if n == 0:
            expect[x == 0] = 1.0
        else:
            expect[np.isclose(x, c0 * t, rtol=0, atol=1e-12)] = 0.5
            expect[np.isclose(x, -c0 * t, rtol=0, atol=1e-12)] = 0.5
            shear[np.isclose(x, c0 * t, rtol=0, atol=1e-12)] = 0.5 * c0
            shear[np.isclose(x, -c0 * t, rtol=0, atol=1e-12)] = -0.5 * c0
        assert expect.sum() == 1.0                           # both peaks fall on column centres
        np.testing.assert_array_equal(R, expect)
        np.testing.assert_allclose(Rs, shear, rtol=1e-15, atol=1e-16)
        np.testing.assert_array_equal(ds.response_samples.sel(response_depth=d).values[0], expect)
    # the network is the regular lattice: no arching, depth n·a/(2c0), no spread of F_t
    np.testing.assert_array_equal(ds.arch_total.values, 0)
    np.testing.assert_allclose(ds.gen_depth_mean.values, np.arange(H) * 0.5 / c0, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(ds.gen_depth_var.values, 0.0, atol=1e-26)
    np.testing.assert_allclose(ds.profile_mean.values, np.arange(1, H + 1), rtol=1e-15)
    np.testing.assert_allclose(ds.profile_var.values, 0.0, atol=1e-24)
    # centroid [x] = 0 in every realisation (the two peaks balance), exactly
    np.testing.assert_allclose(ds.centroid_mean.values, 0.0, atol=1e-12)


def test_delta_peaks_in_float32_too():
    """float32: the halvings are exact in any precision, so the peaks are still exactly 0.5."""
    res = response(1.0, 5.0, precision="float32")
    x = response_x(res.plan, H)
    R = res.dataset.response_mean.sel(response_depth=H).values
    np.testing.assert_array_equal(R[np.abs(np.abs(x) - 0.5 * (H - 1)) < 1e-9], [0.5, 0.5])
    assert np.count_nonzero(R) == 2
