"""Tail exponent of the vertical-force histogram for t_D = 10a, Δ = 0.1 (section ``numerics``).

The paper: "For larger t_D, the tail of the probability distribution for
large forces is of the form exp -w^β, where 2 > β > 1 ... For t_D = 10a and
Δ = 0.1, we found β ≃ 1.6."  The paper does not give the silo's size, the
depth or the fitting window, so the protocol here is:

* silo 1000a wide (as figure ``histo3leg``), c0 = 1, w_g = 1, no overload;
  t_D = 10a, i.e. a restart every 20 generations (a generation is a/(2c0) deep);
* the histogram of u = F_t/<F_t> at the bottom of a silo 1000a deep
  (generations 1981..2000: one whole restart cycle, so that the phase within
  the cycle is averaged), 120 bins on [0, 6) plus the over-flow;
* β from the binned maximum-likelihood fit of ln P ≈ -(u/s)^β over u >= 2
  (:func:`grainstress.observables.tail.fit_tail_counts`); negatives are
  outside the fitted window.

Measured (NumPy reference, ``python -m benchmarks.characteristics``; errors
from the spread of 16 independent sub-ensembles of 32 realisations, about
1.5 times the Fisher errors because forces of one silo are correlated)::

    depth     negative F_t   β(u >= 1.5)   β(u >= 2)      β(u >= 2.5)    β(u >= 3)
    100a      0.0047         2.90 ± 0.02   2.37 ± 0.07    --             --
    300a      0.040          2.54 ± 0.01   2.25 ± 0.03    2.03 ± 0.04    1.9 ± 0.3
    1000a     0.098          2.23 ± 0.01   2.017 ± 0.013  1.86 ± 0.02    1.76 ± 0.06
    3000a     0.142          2.09 ± 0.01   1.93 ± 0.01    1.80 ± 0.02    1.68 ± 0.03

(512 realisations; the reading t_D = 10 generations = 5a gives 2.06 ± 0.02
at 1000a, u >= 2).  **Discrepancy with the paper**: at the protocol's depth
and window β = 2.02 ± 0.01, i.e. a Gaussian-like tail, 30σ away from 1.6.
The effective exponent is not a constant: it decreases with the depth and
with the fitting threshold (1.68 ± 0.03 at 3000a, u >= 3), and the
histogram has not become stationary by 3000a (its relative width grows
slowly: 0.39, 0.59, 0.78, 0.96 at 100a, 300a, 1000a, 3000a), although the
paper says that with restarts "the numerical histograms do reach a
stationary limit".  So the paper's 1.6 may belong to a deeper silo or a
farther window; the tests assert what this scheme gives.

CI size: 32 realisations, β(u >= 2) over 8 seeds: 2.006 mean, 0.062
standard deviation; the test asserts |β - 2.017| <= 4 × 0.062, that β
exceeds 1.6 by more than 3 of those deviations (the paper's value is 6.5
deviations below the mean), and the fraction of negative forces
0.0977 ± 0.0010 (8 seeds) within 5 deviations.
"""
import numpy as np
import pytest

import grainstress
from grainstress.backends.select import cuda_present
from grainstress.observables.tail import fit_tail_counts

W, H, N_D = 1000, 2000, 20
BINS, U_MAX = 120, 6.0
REFERENCE, REF_ERR = 2.017, 0.013         # 512 realisations, seed 0
CI_SD = 0.062                              # β of 32 realisations, spread over 8 seeds
NEG, NEG_SD = 0.0977, 0.0010


def tail_beta(realisations, seed, backend="numpy", device="cpu", u_min=2.0):
    s = grainstress.Scene.from_dict({
        "silo": {"width": W, "height": H},
        "model": {"kind": "characteristics", "c0": 1.0, "delta": 0.1, "restart_depth": 10.0},
        "ensemble": {"realisations": realisations, "seed": seed},
        "observe": {"depths": list(range(H - N_D + 1, H + 1)), "histogram": {"bins": BINS, "u_max": U_MAX},
                    "profile": False},
        "run": {"backend": backend, "device": device}})
    ds = grainstress.run(s).dataset
    counts = ds.hist_counts.values.sum(axis=0)
    under, over = int(ds.hist_under.sum()), int(ds.hist_over.sum())
    fit = fit_tail_counts(counts, np.linspace(0.0, U_MAX, BINS + 1), u_min, over=over)
    return fit, under / (counts.sum() + under + over)


def test_tail_exponent_td10_delta01_ci_size():
    fit, neg = tail_beta(32, seed=1)
    assert abs(fit.beta - REFERENCE) <= 4 * CI_SD, fit
    assert fit.beta - 1.6 > 3 * CI_SD                   # the paper's 1.6 is not what this scheme gives
    assert abs(neg - NEG) <= 5 * NEG_SD, neg


@pytest.mark.slow
def test_tail_exponent_td10_delta01_full():
    """512 realisations on the CPU (about 5 minutes), 4096 on a GPU (Warp, CUDA).

    Marked slow: deselected in CI (-m "not slow"); run with -m slow on the GPU machine."""
    gpu = cuda_present()
    R = 4096 if gpu else 512
    fit, neg = tail_beta(R, seed=1, backend="warp" if gpu else "numpy", device="cuda" if gpu else "cpu")
    err = REF_ERR * np.sqrt(512 / R)
    assert abs(fit.beta - REFERENCE) <= 4 * np.hypot(REF_ERR, err), fit
