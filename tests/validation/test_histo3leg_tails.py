"""Tails of the vertical force in the three-leg model (section 5, figure ``histo3leg``).

The paper: "P(w) shows an exponential tail for large values of w when the disorder is maximum
[p_M = 1], while it is better fitted by a stretched exponential, log P(w) ~ -w^β with β > 1, for
smaller values of p_M"; at p_M = 0.5 the histogram is "nearly gaussian".

Protocol: the lattice three-leg model (eqs. ``wemicro1``/``wemicro2``, tan ψ = 1, p uniform in
[0, p_M]), periodic, 256 rows deep, W = 256 with 256 realisations (``--full``: W = 1000 as in the
figure, 512 realisations); the histogram of u = σzz/<σzz> at the bottom, 60 bins on [0, 6) plus
the over-flow; β from the binned maximum-likelihood fit of ln P ≈ -(u/s)^β over u >= 1.2
(:func:`grainstress.observables.tail.fit_tail_counts`).  Error bars: the fit's Fisher error,
inflated 1.5× for the correlations between the forces of one silo (the inflation measured from
sub-ensembles in tests/characteristics/test_tail_exponent_td10.py; here the spread over seeds 1-4
is 0.05 at p_M = 1 and 0.10 at p_M = 0.5, against Fisher errors 0.043 and 0.098).

Measured (CI size, seeds 1-4): β = 1.81-1.94 at p_M = 1 and 2.87-3.10 at p_M = 0.5; var(u) = 0.43
and 0.106.  At --full (W = 1000, 512 realisations, seed 1): 1.871 ± 0.016 and 3.012 ± 0.035.

**Reading of the paper.** The p_M = 0.5 side is confirmed: β ≈ 3 > 2, faster than a Gaussian in
this window.  The p_M = 1 tail is much heavier, but its effective exponent at this depth is 1.8-1.9,
not 1: the lattice model's tail is not yet exponential at 256 rows (with 64 realisations of W = 256,
β(u >= 1.5) = 2.1, 1.7 and 1.5 at depths 256, 1024 and 4096: it falls with depth).  The paper's
silos for p_M = 1 were deeper (its legend lists several heights) and it does not give the fitting
window, so the test asserts the ordering and the p_M = 0.5 value, and records the p_M = 1 value
as measured rather than as the paper's β = 1.
"""
from functools import lru_cache

import numpy as np

import grainstress
from grainstress.observables.tail import fit_tail_counts

U_MIN = 1.2
INFLATE = 1.5      # Fisher error -> error with the correlations within a silo (see the module doc)


@lru_cache(maxsize=None)
def _tail(p_max: float, full: bool):
    """(β, inflated error, var(u)) of the three-leg model at the bottom of a 256-row silo."""
    W, R, H = (1000, 512, 256) if full else (256, 256, 256)
    s = grainstress.Scene.from_dict({
        "name": "histo3leg", "silo": {"width": W, "height": H},
        "model": {"kind": "three_leg", "tan_psi": 1.0, "p": {"kind": "uniform", "p_max": p_max}},
        "ensemble": {"realisations": R, "seed": 1},
        "observe": {"depths": [H], "histogram": {"bins": 60, "u_max": 6.0}, "profile": False}})
    ds = grainstress.run(s).dataset.sel(hist_depth=H)
    f = fit_tail_counts(ds.hist_counts.values, np.linspace(0.0, 6.0, 61), U_MIN, int(ds.hist_over))
    return f.beta, INFLATE * f.beta_err, float(ds.hist_u_var)


def test_histo3leg_pM_half_tail_is_faster_than_gaussian(full):
    beta, err, _ = _tail(0.5, full)
    assert beta - 3 * err > 2.0, (beta, err)             # "nearly gaussian": β > 2 by more than 3σ


def test_histo3leg_maximal_disorder_has_the_heavier_tail(full):
    b1, e1, v1 = _tail(1.0, full)
    b5, e5, v5 = _tail(0.5, full)
    assert b5 - b1 > 3 * np.hypot(e1, e5), (b1, e1, b5, e5)     # p_M = 1 decays more slowly
    assert 1.0 < b1 < 2.0, (b1, e1)                             # stretched, between exponential and Gaussian
    # the width: var(u) at p_M = 1 is 4x that at p_M = 0.5 (0.43 against 0.106 measured); 3x is far
    # outside the statistics (relative error of var(u) ~ 1 % with W·R = 65536 correlated samples)
    assert v1 > 3 * v5, (v1, v5)

