"""The paper's four statements on the restarted characteristics network (section ``numerics``), as
statistical tests, under the default reading of the restart and under the one that settles.

"In this case, the numerical histograms do reach a stationary limit. We note that:
 -- The total probability of negative forces is reduced when t_D is smaller.
 -- For t_D ~ a, the histogram is very nearly gaussian around the average force.
 -- For larger t_D, the tail ... is of the form exp -w^β, where 2 > β > 1, where β is decreasing
    towards one as t_D increases, or for increasing disorder. For t_D = 10a and Δ = 0.1, β ≃ 1.6."

Readings (scene keys ``model.restart`` / ``restart_shear``; grainstress/theory/NOTES.md reading 34):
``cic`` (the default, both components deposited cloud-in-cell) and ``cic_staggered/reset`` (the
deposit onto the half-shifted lattice, new points with F_x = 0).  c0 = 1, Δ = 0.1, a periodic silo
of 64 a, 32 realisations (CI; ``--full``: 256 a and 128).

Statistics are per realisation (its W points over one restart cycle, the n_D generations ending at
the depth, so that the phase within the cycle is averaged) and their error bars the standard error
of the mean over the realisations (independent by construction).  Cuts: 5 standard errors where a
difference must show (one-sided p ≈ 3e-7), 4 where it must not (two-sided p ≈ 6e-5).

Statement 1, stationarity: var(u) of the cycles ending at 200a, 400a and 800a.  Measured (CI):
``cic`` 0.26, 0.40, 0.56 (still broadening, about as t^0.5; the test: 200a against 800a),
``cic_staggered/reset`` 0.084 at 400a and 800a (the test: 400a against 800a, past its approach).
Statement 2: the negative fraction at 400a, t_D = 1a against 10a (``cic``: 0.0003 against 0.05) or 20a
(``cic_staggered/reset``: 0 against 0.008).  Statement 3, t_D = a: skewness and excess kurtosis of u
within 3 errors of |skew| <= 0.2 and |excess kurtosis| <= 0.6, a tenth of those of the exponential law
(2 and 6; the strong-disorder scalar tail of eq. exptail); measured ``cic`` 0.03, 0.0 and
``cic_staggered/reset`` 0.04, 0.4.  Statement 4 (β) needs the tail over many realisations: its test
is slow (``-m slow``, below), β from the benchmark's estimator (:mod:`grainstress.observables.stationarity`).
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np
import pytest

from tests.conftest import make_scene
from tests.helpers.characteristics import generations

DELTA = 0.1
READINGS = {"cic": (), "cic_staggered/reset": (("restart", "cic_staggered"), ("restart_shear", "reset"))}


@lru_cache(maxsize=None)
def cycles(reading: str, t_d: float, depth: float, width: int = 64, realisations: int = 32, seed: int = 0):
    """Per realisation, over the restart cycles ending at depth/4, depth/2 and depth (a): var, skewness,
    excess kurtosis of u = F_t/(d·w_g) and the fraction of negative F_t; {t: {stat: (R,) array}}."""
    H, n_d = int(2 * depth), int(2 * t_d + 0.5)
    s = make_scene(silo={"width": width, "height": H}, ensemble={"realisations": realisations, "seed": seed},
                   model={"kind": "characteristics", "c0": 1.0, "delta": DELTA, "restart_depth": t_d,
                          **dict(READINGS[reading])})
    ends = [n_d * ((H // 4) // n_d), n_d * ((H // 2) // n_d), n_d * (H // n_d)]
    kept = {e: [] for e in ends}
    for n, _, _, new, _, _ in generations(s):
        d = n + 2                                           # depth (generation + 1) of the children
        for e in ends:
            if e - n_d < d <= e:
                kept[e].append(new.f[1] / d)               # <F_t>_d = d·w_g exactly (w_g = 1, no overload)
    out = {}
    for e in ends:
        u = np.concatenate(kept[e], axis=1)                 # (R, n_D·W)
        dev = u - u.mean(axis=1, keepdims=True)
        var = (dev ** 2).mean(axis=1)
        out[e / 2] = {"var": var, "skew": (dev ** 3).mean(axis=1) / var ** 1.5,
                      "kurt": (dev ** 4).mean(axis=1) / var ** 2 - 3.0, "negative": (u < 0).mean(axis=1)}
    return out


def mean_sem(x):
    x = np.asarray(x, dtype=float)
    return x.mean(), x.std(ddof=1) / np.sqrt(x.size)


@pytest.fixture(scope="module")
def size(full):
    return {"width": 256, "realisations": 128} if full else {}


def test_default_restart_histogram_keeps_broadening(size):
    c = cycles("cic", 10.0, 800.0, **size)
    d, e = mean_sem(c[800.0]["var"] - c[200.0]["var"])             # paired: the same realisations
    assert d > 5 * e, (d, e)
    assert d > 0.5 * c[200.0]["var"].mean()                          # not a small drift: doubles, measured


def test_staggered_reset_restart_histogram_is_stationary(size):
    c = cycles("cic_staggered/reset", 10.0, 800.0, **size)
    d, e = mean_sem(c[800.0]["var"] - c[400.0]["var"])
    assert abs(d) < 4 * e, (d, e)
    assert e < 0.08 * c[400.0]["var"].mean()                         # power: a 40 % drift (cic's) is 5 errors


@pytest.mark.parametrize("reading,large", [("cic", 10.0), ("cic_staggered/reset", 20.0)])
def test_fewer_negative_forces_for_smaller_restart_depth(reading, large, size):
    big = mean_sem(cycles(reading, large, 800.0 if large == 10.0 else 400.0, **size)[400.0]["negative"])
    small = mean_sem(cycles(reading, 1.0, 400.0, **size)[400.0]["negative"])
    assert big[0] - small[0] > 5 * np.hypot(big[1], small[1]), (reading, big, small)


@pytest.mark.parametrize("reading", list(READINGS))
def test_restart_depth_of_one_spacing_gives_a_nearly_gaussian_histogram(reading, size):
    c = cycles(reading, 1.0, 400.0, **size)[400.0]
    for stat, bound in (("skew", 0.2), ("kurt", 0.6)):
        m, e = mean_sem(c[stat])
        assert abs(m) - 3 * e < bound, (reading, stat, m, e)


@pytest.mark.slow
def test_tail_exponent_brackets_the_papers_only_through_the_fitting_window():
    """Statement 4 (about two minutes on 2 cores; the benchmark's estimator and sizes, benchmarks/RESULTS.md
    §4b): β by maximum likelihood of ln P ≈ -(u/s)^β, jackknife errors over 16 groups of granules.

    Under ``cic_staggered/reset`` (stationary to 2-4 % per doubling of depth here) the histogram pooled
    over 400-800a (256 a wide, 512 realisations) gives β = 2.07 ± 0.01 on u >= 1.5 and 1.11 ± 0.07 on
    u >= 2: the paper's 1.6 lies between two windows of one histogram, each more than 5 errors away.
    Under the default ``cic`` the last cycle before 800a (64 a, 256 realisations) gives 2.25 ± 0.04 on
    u >= 1.5: above 2 and 5 errors above 1.6."""
    from benchmarks.characteristics import table_run

    row = table_run("cic_staggered/reset", DELTA, 10.0, 256, 800.0, 512, batch=256, pool_from=400.0)
    (b15, e15), (b2, e2) = row["pooled"]["beta_1.5"], row["pooled"]["beta_2"]
    assert b15 - 1.6 > 5 * e15 and 1.6 - b2 > 5 * e2, (b15, e15, b2, e2)
    cic = table_run("cic", DELTA, 10.0, 64, 800.0, 256, batch=256)
    b, e = cic["windows"][-1]["beta_1.5"]
    assert b > 2.0 and b - 1.6 > 5 * e, (b, e)
