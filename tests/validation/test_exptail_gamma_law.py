"""P(w/<w>) deep in a wide silo with uniform q is the Gamma law of parameter N
(eq. ``exptail`` for N = 2: P*(u) = 4u e^{-2u}).

The finite-depth bias shrinks slowly.  Measured here (NumPy reference,
512 x 2048 periodic silo, 64 realisations, seed 5): the variance of u falls
short of 1/N by Δ(d) ≈ c_N/√d, with c_2 ≈ 1.1 (Δ = 0.173, 0.101, 0.051,
0.024 at d = 32, 128, 512, 2048) and c_3 ≈ 0.5 (0.076, 0.040, 0.022, 0.010).
The same numbers come out of an independent 10-line NumPy implementation
with another RNG, so this is the model's own slow approach, not a bug: the
uniform top row (zero variance) and the negative neighbour correlations it
creates decay diffusively.  The tests assert that law, then compare the
deepest histogram with the Gamma density within error bars widened by the
remaining bias.
"""
import numpy as np
import pytest
from scipy import stats

import grainstress

DEPTHS = [32, 128, 512, 2048]
C_N = {2: 1.1, 3: 0.5}


@pytest.fixture(scope="module", params=[2, 3], ids=["N2", "N3"])
def deep_silo(request, full):
    N = request.param
    # CI: the NumPy reference, 64 realisations; --full: 1024 on the fastest backend (the bias law and the
    # tolerances below do not depend on the ensemble size, which only shrinks the statistical part)
    s = grainstress.Scene.from_dict({
        "silo": {"width": 512, "height": 2048}, "model": {"legs": N, "q": {"family": "uniform"}},
        "ensemble": {"realisations": 1024 if full else 64, "seed": 5},
        "observe": {"depths": DEPTHS, "histogram": {"bins": 30, "u_max": 6.0}, "profile": False},
        "run": {"backend": "auto" if full else "numpy"}})
    return N, grainstress.run(s).dataset


def test_exptail_finite_depth_bias_shrinks_as_inverse_sqrt_depth(deep_silo):
    N, ds = deep_silo
    bias = np.array([1.0 / N - float(ds.hist_u_var.sel(hist_depth=d)) for d in DEPTHS])
    assert np.all(np.diff(bias) < 0) and np.all(bias > 0)          # approaches 1/N from below
    # statistical error of var(u): ~ var·sqrt(2/n_eff) ≈ 0.006 (N=2), 0.004 (N=3) with n_eff ~ W·R
    scaled = bias * np.sqrt(DEPTHS)
    np.testing.assert_allclose(scaled, C_N[N], rtol=0.35)


def test_exptail_gamma_law_of_parameter_N_deep_in_the_silo(deep_silo):
    N, ds = deep_silo
    d = DEPTHS[-1]
    n = ds.hist_counts.sel(hist_depth=d).values.astype(float)
    total = n.sum() + float(ds.hist_over.sel(hist_depth=d)) + float(ds.hist_under.sel(hist_depth=d))
    edges = np.linspace(0.0, 6.0, 31)
    p_gamma = np.diff(stats.gamma.cdf(edges, a=N, scale=1.0 / N))
    # error bars: multinomial, inflated x2 for the (weak) site-to-site correlations
    sigma = 2.0 * np.sqrt(p_gamma * (1 - p_gamma) / total)
    # plus the remaining finite-depth bias: the density moves by <= 2·Δ(d)·max P ≈ 0.012 (N=2)
    bias = 2.0 * C_N[N] / np.sqrt(d) * p_gamma.max()
    assert np.all(np.abs(n / total - p_gamma) <= 4 * sigma + bias)
    assert float(ds.hist_under.sel(hist_depth=d)) == 0                  # weights are positive


def test_exptail_tail_is_exponential_with_rate_N(deep_silo):
    N, ds = deep_silo
    d = DEPTHS[-1]
    u = ds.w_bin.values
    p = ds.hist_density.sel(hist_depth=d).values
    n = ds.hist_counts.sel(hist_depth=d).values
    m = (u > 1.5) & (u < 4.5) & (n > 50)
    slope = np.polyfit(u[m], np.log(p[m] / u[m] ** (N - 1)), 1, w=np.sqrt(n[m]))[0]
    # Gamma(N) gives slope -N; measured -2.07 (N=2) and -2.97 (N=3) at d = 2048
    assert abs(slope + N) < 0.25
