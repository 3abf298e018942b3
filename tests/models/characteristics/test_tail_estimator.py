"""The maximum-likelihood tail exponent (:mod:`grainstress.observables.tail`) on synthetic samples.

* Samples of the model itself, p(u | u >= u_min) ∝ exp(-(u/s)^β) (a
  Weibull-like stretched exponential, drawn exactly through y = (u/s)^β ~
  truncated Gamma(1/β)): the fitted β lies within 4 of its own error bars
  (the observed-information error is exact asymptotically for independent
  samples), unbinned and binned alike; the binned fit on fine bins agrees
  with the unbinned one within half an error bar.
* Weibull samples, P(u) = β u^{β-1} e^{-u^β}: the pure form has no
  prefactor, so on a Weibull it converges to the exponent β* that minimises
  the Kullback–Leibler distance, not to β.  β* is computed exactly (binned
  fit of the exact bin probabilities); from u_min = 1.5, β = 1.6 gives
  β* = 1.77.  The sample fit lies within 4 error bars of β*.  This is the
  size of the bias one should expect when quoting "ln P ~ -w^β" from a
  finite window of a distribution with a power-law prefactor.
* Calibration (slow): over repetitions, the spread of β̂ matches the
  reported error within 30% (measured 0.167 vs 0.179, 12 runs of 3000).
"""
import numpy as np
import pytest
from scipy import stats

from grainstress.observables.tail import fit_tail_counts, fit_tail_samples, sample_tail


@pytest.mark.parametrize("beta", [1.0, 1.6, 2.2])
def test_stretched_exponential_samples_give_back_beta(beta):
    rng = np.random.default_rng(int(10 * beta))
    u = sample_tail(20_000, beta, 0.5, 1.0, rng)
    f = fit_tail_samples(u, 1.0)
    assert f.n_tail == 20_000 and f.u_min == 1.0
    assert abs(f.beta - beta) < 4 * f.beta_err, f
    assert abs(f.scale - 0.5) < 4 * f.scale_err, f
    edges = np.linspace(0.0, 8.0, 401)
    counts, _ = np.histogram(u, edges)
    g = fit_tail_counts(counts, edges, 1.0, over=int((u >= 8.0).sum()))
    assert g.n_tail == 20_000
    assert abs(g.beta - f.beta) < 0.5 * f.beta_err, (f, g)


def test_weibull_samples_converge_to_the_kl_exponent():
    beta, u_min = 1.6, 1.5
    edges = np.linspace(0.0, 8.0, 401)
    p = np.diff(stats.weibull_min.cdf(edges, beta))
    star = fit_tail_counts(p * 1e7, edges, u_min, over=stats.weibull_min.sf(8.0, beta) * 1e7).beta
    assert star == pytest.approx(1.77, abs=0.01)                       # the bias of the pure form
    f = fit_tail_samples(np.random.default_rng(7).weibull(beta, 200_000), u_min)
    assert abs(f.beta - star) < 4 * f.beta_err, (f, star)


def test_too_few_samples_is_an_error():
    with pytest.raises(ValueError, match="at least 10 samples"):
        fit_tail_samples(np.array([1.0, 2.0, 3.0]), 0.5)
    with pytest.raises(ValueError, match="len\\(edges\\) = len\\(counts\\) \\+ 1"):
        fit_tail_counts(np.ones(5), np.arange(5.0), 1.0)


@pytest.mark.slow
def test_error_bar_is_calibrated():
    rng = np.random.default_rng(11)
    fits = [fit_tail_samples(sample_tail(3000, 1.6, 0.5, 1.0, rng), 1.0) for _ in range(12)]
    spread = np.std([f.beta for f in fits], ddof=1)
    assert abs(spread / np.mean([f.beta_err for f in fits]) - 1.0) < 0.3
