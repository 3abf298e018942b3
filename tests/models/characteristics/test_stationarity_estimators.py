"""The estimators of the restart table (grainstress/observables/stationarity.py) on synthetic granules
whose law is known: forces F_t = d·u with u drawn from a law of mean 1 at every generation d.

* stationary u ~ Gamma(k = 25) (var 1/25): var(u) of a window within 4 jackknife errors of 0.04, the
  drift exponent α within 4 errors of 0, the negative fraction 0;
* u ~ 1 + sqrt(d/20)·N(0, 0.2²) (var growing as d): α is the window averages' ratio, within 4 errors;
* the jackknife of a mean over k equal groups is the textbook standard error of the group means (an
  identity, to 1e-12);
* a tail fit started from the pooled fit (``near=``) lands on the optimum of the default starts
  (1e-3 in β: both polish to the optimiser's tolerance along the β-s ridge).
"""
import numpy as np

from grainstress.observables.moments import Moments
from grainstress.observables.stationarity import Granules, jackknife, restart_statistics, window_generations
from grainstress.observables.tail import fit_tail_counts

W, G, H, N_D = 64, 16, 80, 10
BINS, U_MAX = 120, 6.0
EDGES = np.linspace(0.0, U_MAX, BINS + 1)


def synthetic(draw, seed=0, points=W * 32):
    """Granule summaries as a kernel returns them: profile moments at every depth, histogram counts."""
    rng = np.random.default_rng(seed)
    grans = []
    for _ in range(G):
        u = np.stack([draw(rng, d, points) for d in range(1, H + 1)])          # (H, points)
        ft = u * np.arange(1, H + 1)[:, None]
        b = np.clip(np.floor(u / U_MAX * BINS).astype(int) + 1, 0, BINS + 1)
        b[u < 0] = 0
        counts = np.stack([np.bincount(row, minlength=BINS + 2) for row in b])
        grans.append({"profile": Moments.of(ft, axes=(1,)), "hist_counts": counts})
    return Granules.from_batches(grans, tuple(range(1, H + 1)))


def stats(gr):
    return restart_statistics(gr, n_d=N_D, windows=[H // 2, H], generation_depth=0.5,
                              nominal_means=np.arange(1.0, H + 1), edges=EDGES, u_mins=(), groups=G)


def test_stationary_gamma_law_has_no_drift():
    st = stats(synthetic(lambda rng, d, n: rng.gamma(25.0, 1 / 25.0, n)))
    for row in st["windows"]:
        v, e = row["var_u"]
        assert abs(v - 0.04) < 4 * e, (v, e)
        assert row["negative"][0] == 0.0
    a, e = st["alpha"]
    assert abs(a) < 4 * e and e < 0.05, (a, e)


def test_variance_growing_as_depth_has_drift_exponent_one():
    st = stats(synthetic(lambda rng, d, n: 1.0 + np.sqrt(d / 20.0) * rng.normal(0.0, 0.2, n)))
    a, e = st["alpha"]
    # the window average of var(u) ∝ d over d = w - 9 ... w: ratio (75.5/35.5) for w = 80, 40, not 2
    expect = np.log(75.5 / 35.5) / np.log(2.0)
    assert abs(a - expect) < 4 * e, (a, e, expect)


def test_jackknife_of_a_mean_is_the_standard_error_of_the_group_means():
    x = np.random.default_rng(2).normal(size=64)
    full, err = jackknife(lambda i: x[i].mean(), 64, groups=16)
    g = x.reshape(16, 4).mean(axis=1)
    assert abs(full - x.mean()) < 1e-15
    assert abs(err - g.std(ddof=1) / np.sqrt(16)) < 1e-12


def test_tail_fit_from_a_nearby_fit_finds_the_same_optimum():
    gr = synthetic(lambda rng, d, n: rng.gamma(4.0, 0.25, n), seed=3)
    c = gr.counts[:, [gr.hist_depths.index(d) for d in window_generations(H, N_D)]].sum(axis=(0, 1))
    fit = fit_tail_counts(c[1:-1], EDGES, 1.5, over=int(c[-1]))
    sub = gr.counts[:8][:, -N_D:].sum(axis=(0, 1))
    cold = fit_tail_counts(sub[1:-1], EDGES, 1.5, over=int(sub[-1]))
    warm = fit_tail_counts(sub[1:-1], EDGES, 1.5, over=int(sub[-1]), near=fit)
    assert abs(warm.beta - cold.beta) < 1e-3, (warm.beta, cold.beta)
    assert abs(warm.loglik - cold.loglik) < 1e-6
