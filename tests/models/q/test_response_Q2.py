"""The point-source response (eqs. ``Q1``, ``Q2``).

* ``fixed`` q, N = 2: G is exactly the binomial kernel of steps ±1/2.
* Any q family with <q_k> = 1/N: the *averaged* response is exactly the bare
  lattice kernel G0 (Itô: each bond appears once on a path, eq. ``Q2``);
  tested within statistical error bars.
"""
import numpy as np
import pytest
from scipy import stats

import grainstress
from grainstress.formulae.lattice import leg_offset
from grainstress.observables.layout import response_x


def lattice_G0(legs, width, depth, source):
    """Fixed-q propagation on the lattice (the bare kernel), independent of the kernels."""
    g = np.zeros(width)
    g[source] = 1.0
    for t in range(depth - 1):
        new = np.zeros(width)
        for k in range(legs):
            new += np.roll(g / legs, leg_offset(k, legs, t))
        g = new
    return g


def test_fixed_q_N2_response_is_exact_binomial(scene_factory):
    s = scene_factory(silo={"width": 64, "height": 40}, model={"legs": 2, "q": {"family": "fixed"}},
                      observe={"response": {"depths": [1, 2, 9, 40], "source": 30}}, ensemble={"realisations": 3})
    res = grainstress.run(s)
    ds = res.dataset
    for d in (1, 2, 9, 40):
        t = d - 1
        x = response_x(res.plan, d)                 # physical x relative to the source
        k = x + t / 2.0                             # number of right steps
        expect = np.where((k >= 0) & (k <= t) & (np.abs(k - np.round(k)) < 1e-9),
                          stats.binom.pmf(np.round(k), t, 0.5), 0.0)
        got = ds.response_mean.sel(response_depth=d).values
        np.testing.assert_allclose(got, expect, rtol=1e-12, atol=1e-15)
        assert float(ds.response_var.sel(response_depth=d).max()) <= 1e-28   # no disorder: no spread


@pytest.mark.parametrize("legs,q", [(2, {"family": "uniform"}), (3, {"family": "uniform"}),
                                    (2, {"family": "binary"}), (3, {"family": "power", "gamma": 0.5})],
                         ids=["N2-uniform", "N3-uniform", "N2-binary", "N3-power"])
def test_averaged_response_is_bare_G0(scene_factory, legs, q):
    W, H, src = 48, 24, 20
    s = scene_factory(silo={"width": W, "height": H}, model={"legs": legs, "q": q},
                      observe={"response": {"depths": [6, 24], "source": src}, "profile": False},
                      ensemble={"realisations": 2000, "seed": 11})
    ds = grainstress.run(s).dataset
    for d in (6, 24):
        G0 = lattice_G0(legs, W, d, src)
        mean = ds.response_mean.sel(response_depth=d).values
        sem = ds.response_sem.sel(response_depth=d).values
        on = G0 > 1e-3                                # sites the kernel reaches with weight
        pulls = (mean[on] - G0[on]) / sem[on]
        # with ~30 sites, max |pull| < 4.5 fails by chance with p < 1e-3; chi2/dof < 1.6 at p ~ 1e-2
        assert np.abs(pulls).max() < 4.5, pulls
        assert (pulls ** 2).mean() < 1.6
        np.testing.assert_allclose(mean[~on], G0[~on], atol=5e-3)
        # the response is a probability kernel: Σ_x G = 1 in every realisation (periodic sides)
        assert abs(mean.sum() - 1.0) < 1e-12
