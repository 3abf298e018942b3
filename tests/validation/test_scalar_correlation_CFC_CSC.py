"""The scalar model's correlation is structureless (section 2, eqs. ``CFC`` and ``CSC``; figures ``CFCfig``,
``CSCfig``): B(x,t) = C(0,t) - C(x,t) has a jump at one lattice spacing and then goes monotonically to its
plateau, with no second peak (the tensorial model has one at x = 2c_R·t, test_tensorial_correlation_peak),
over a length that grows diffusively, ∝ √t.

The runs are those of ``grainstress report`` (W = 256, H = 128, depths 32 and 128, lags up to 64; 512
realisations, 4096 with ``--full``), grain weight 0 so that only the overload's fluctuations propagate.
Measured at CI size (Taichi, seed 4): under a random overload B/B_plateau = 0.36 at x = 1, then rises
to 0.9 at x ≈ 8 (t = 32) and x ≈ 15 (t = 128); the half-rise lag above the jump is 4.6 and 9.3 columns,
ratio 2.02 (2.02 at --full) against √(128/32) = 2.  Under a constant overload B overshoots (1.12 at x = 1) and decays to
the plateau.  Tolerances: 3σ from the per-lag standard errors (corr_sem) for every monotonicity step;
for the width ratio ±15 %, of which the statistics give ~4 % (σ(B)/B ≈ 1 % at the half-rise, where B
rises by ~0.1 of its plateau per column) and the rest is the lattice: the jump and the first lags do not
scale with √t.
"""
from functools import lru_cache

import numpy as np
import pytest

from grainstress.report.scalar_figures import _correlation_run

@lru_cache(maxsize=None)
def _run(name, size):
    """{t: (B(x,t), standard error of C(x,t))} of the report's run for figure ``name``."""
    ds = _correlation_run(name, size)     # the built-in scene of the figure (random / constant overload)
    out = {}
    for t in ds.corr_depth.values:
        C = ds.correlation.sel(corr_depth=t).values
        out[int(t)] = (C[0] - C, ds.corr_sem.sel(corr_depth=t).values)
    return out


def _steps_sigma(sem):
    """σ of B(x+1) - B(x) from the standard errors of C at the two lags (conservative: no covariance)."""
    return np.sqrt(sem[1:-1] ** 2 + sem[2:] ** 2)


@pytest.mark.parametrize("name", ["CFCfig", "CSCfig"])
def test_CFC_CSC_no_second_peak_monotone_approach_to_the_plateau(name, full):
    by_depth = _run(name, "full" if full else "ci")
    for t, (B, sem) in by_depth.items():
        plateau = B[-8:].mean()
        dist = np.abs(B[1:] - plateau)                      # from x = 1 on, the distance to the plateau ...
        steps = np.diff(dist)
        # ... never grows by more than 3σ: a second peak (or dip) would
        assert np.all(steps <= 3 * _steps_sigma(sem)), (name, t, steps.max())
        side = np.sign(B[1] - plateau)                       # below it (random) or above it (constant)
        assert side == (-1 if name == "CFCfig" else 1), (name, t, B[1], plateau)


def test_CFC_correlation_length_grows_as_sqrt_t(full):
    # the random overload's rise (the constant overload's approach is a one-lag overshoot: no width)
    by_depth = _run("CFCfig", "full" if full else "ci")
    half = {}
    for t, (B, _) in by_depth.items():
        plateau = B[-8:].mean()
        b = (B[1:] - B[1]) / (plateau - B[1])               # the rise above the jump, 0 at x = 1, 1 at the plateau
        k = int(np.argmax(b >= 0.5))
        half[t] = 1 + (k - 1) + (0.5 - b[k - 1]) / (b[k] - b[k - 1])    # lag where b = 1/2, interpolated
    ratio = half[128] / half[32]
    assert abs(ratio / 2.0 - 1.0) < 0.15, (half, ratio)
