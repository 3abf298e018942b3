"""The local tail exponent β_loc(u) = d ln(-ln S)/d ln u from histogram counts (grainstress/observables/tail_slope.py).

* S from the counts is exact at the edges (a hand-counted histogram).
* On a Weibull law, S = exp(-u^β) exactly, so ln(-ln S) = β ln u and the survival slope is β on every
  window: from the exact bin probabilities to rounding (1e-6; the bins near the peak carry ~1e-16 of
  float64 error), whatever the bin width.
* From K = 16 independent multinomial batches of 2^17 sites, the estimate lies within the Bonferroni
  quantile of Student's t with K - 1 degrees of freedom (α = 1e-3 over the windows: the project's
  comparisons' level) of β in units of its jackknife error; over 60 such samples the spread of
  (β̂ - β)/error is that of t_15 (std 1.07; accepted 0.8..1.4, wide enough for the sampling error of a
  std over 60 x ~12 correlated values).
* The jackknife error of a mean is the standard error s/√K exactly.
"""
import numpy as np
from scipy import stats

from grainstress.observables.tail_slope import (jackknife_error, jackknife_slopes, local_slopes, log_windows,
                                                survival)

BETA, U_MAX, BINS = 1.5, 8.0, 512


def weibull_probabilities(beta=BETA):
    edges = np.linspace(0.0, U_MAX, BINS + 1)
    sf = stats.weibull_min.sf(edges, beta)                 # differences of S: the far bins keep their digits
    return np.concatenate([[0.0], -np.diff(sf), [sf[-1]]])


def test_survival_counts_every_site_at_or_above_each_edge():
    counts = np.array([1, 4, 3, 2, 5])                     # under, bins [0,1) [1,2) [2,3), over
    np.testing.assert_allclose(survival(counts), np.array([14, 10, 7, 5]) / 15)
    assert np.isnan(survival(np.zeros(5))).all()


def test_log_windows_tile_the_range():
    w = log_windows(1.25, 8.0, 0.1)
    assert np.allclose(np.log(w[:, 1] / w[:, 0]), 0.1) and np.allclose(w[1:, 0], w[:-1, 1])
    assert w[0, 0] == 1.25 and w[-1, 1] <= 8.0 < w[-1, 1] * np.exp(0.1)


def test_survival_slope_of_a_weibull_is_beta_on_every_window():
    for beta in (1.2, 1.5, 2.5):
        p = weibull_probabilities(beta)
        b = local_slopes(p * 1e12, U_MAX, log_windows(1.25, U_MAX, 0.1))
        ok = np.isfinite(b)
        assert ok.sum() >= 12
        np.testing.assert_allclose(b[ok], beta, atol=1e-6)


def test_density_slope_follows_the_prefactor():
    """The density P = β u^(β-1) e^(-u^β) has the power-law prefactor S lacks: its local slope is
    (β u^β - (β - 1))/(-ln P) (analytic), within the sub-bins' discretisation (1 %)."""
    w = log_windows(1.25, 4.0, 0.1)
    b = local_slopes(weibull_probabilities() * 1e12, U_MAX, w, "density")
    u = np.sqrt(w[:, 0] * w[:, 1])
    lnP = np.log(BETA) + (BETA - 1) * np.log(u) - u ** BETA
    np.testing.assert_allclose(b, (BETA * u ** BETA - (BETA - 1)) / -lnP, rtol=0.01)


def test_jackknife_error_of_a_mean_is_its_standard_error():
    x = np.random.default_rng(3).normal(size=16)
    loo = (x.sum() - x) / 15
    assert np.isclose(jackknife_error(loo[:, None])[0], x.std(ddof=1) / 4)
    assert np.isnan(jackknife_error(np.array([[1.0]])))[0]


def test_estimate_within_its_jackknife_error_and_the_error_is_calibrated():
    p = weibull_probabilities()
    w = log_windows(1.25, U_MAX, 0.1)
    rng = np.random.default_rng(12)
    z = []
    for trial in range(60):
        t = jackknife_slopes(rng.multinomial(2 ** 17, p, size=16), U_MAX, w)
        ok = t.usable(100)
        assert ok.sum() >= 8
        zt = (t.beta - BETA)[ok] / t.err[ok]
        if trial == 0:
            assert np.all(np.abs(zt) < stats.t.ppf(1 - 1e-3 / (2 * ok.sum()), 15)), zt
        z.append(zt)
    s = np.concatenate(z).std()
    assert 0.8 < s < 1.4, s
