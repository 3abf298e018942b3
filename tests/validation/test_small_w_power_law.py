"""Section 2.1: with rho(q) ∝ q^(γ-1) near q = 0, P*(w) ~ w^(-α) at small w, α = 1 - Nγ.

Measured on the ``power`` family deep in a wide silo: the log-log slope of
P(u) over u in [0.004, 0.2] (8 logarithmic bins regrouped from 1000 linear
ones).  Tolerance: 3 standard errors of the weighted fit plus 0.05 for the
sub-leading small-u corrections (the slope at γ = 0.25 drifts by < 0.03 when
the window moves by a factor 2).
"""
import numpy as np
import pytest

import grainstress
from grainstress.theory import alpha_small_w


@pytest.mark.parametrize("legs,gamma", [(2, 0.25), (3, 0.2)])
def test_small_w_power_law_alpha_is_1_minus_N_gamma(legs, gamma, full):
    H = 1024
    s = grainstress.Scene.from_dict({
        "silo": {"width": 512, "height": H}, "model": {"legs": legs, "q": {"family": "power", "gamma": gamma}},
        "ensemble": {"realisations": 512 if full else 64, "seed": 5},
        "observe": {"depths": [H], "histogram": {"bins": 1000, "u_max": 2.0}, "profile": False},
        "run": {"backend": "auto"}})
    ds = grainstress.run(s).dataset.sel(hist_depth=H)
    n, u = ds.hist_counts.values, ds.w_bin.values
    total = n.sum() + int(ds.hist_over) + int(ds.hist_under)
    edges = np.geomspace(0.004, 0.2, 9)
    idx = np.searchsorted(edges, u)
    counts = np.array([n[idx == k].sum() for k in range(1, len(edges))])
    centres = np.sqrt(edges[1:] * edges[:-1])
    dens = counts / total / np.diff(edges)
    (slope, _), cov = np.polyfit(np.log(centres), np.log(dens), 1, w=np.sqrt(counts), cov=True)
    expect = -alpha_small_w(legs, gamma)
    assert abs(slope - expect) < 3 * np.sqrt(cov[0, 0]) + 0.05, (slope, expect)
