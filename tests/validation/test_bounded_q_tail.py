"""Section 2.1: with q <= q_max < 1 the tail of P*(w) is faster than exponential,
ln P* ~ -w^β with β = ln N / ln(N q_max).

Deep in the silo the sites reaching a grain decorrelate, so the histogram
must equal the mean-field fixed point of eq. ``recu`` for the same q law
(:func:`grainstress.theory.mean_field_fixed_point`), whose asymptotic tail
exponent is β (tested in tests/theory).  The local exponent of that fixed
point approaches β slowly from above; we check both links of the chain.
"""
import numpy as np
from scipy import stats

import grainstress
from grainstress.theory import beta_tail
from grainstress.theory.meanfield import mean_field_fixed_point

Q_MAX = 0.75


def test_bounded_q_histogram_equals_mean_field_fixed_point(full):
    H = 2048
    s = grainstress.Scene.from_dict({
        "silo": {"width": 512, "height": H}, "model": {"legs": 2, "q": {"family": "bounded", "q_max": Q_MAX}},
        "ensemble": {"realisations": 512 if full else 64, "seed": 5},
        "observe": {"depths": [H], "histogram": {"bins": 40, "u_max": 4.0}, "profile": False},
        "run": {"backend": "auto"}})
    ds = grainstress.run(s).dataset.sel(hist_depth=H)
    # for N = 2 each incoming q is uniform on [1 - q_max, q_max]
    u, p, _ = mean_field_fixed_point(stats.uniform(loc=1 - Q_MAX, scale=2 * Q_MAX - 1), N=2, u_max=8.0,
                                     n_u=1601, conv="direct")
    cdf = np.concatenate([[0.0], np.cumsum(0.5 * (p[1:] + p[:-1]) * np.diff(u))])
    expect = np.diff(np.interp(np.linspace(0, 4, 41), u, cdf))
    n = ds.hist_counts.values
    total = n.sum() + int(ds.hist_over)
    sigma = np.sqrt(expect * (1 - expect) / total)
    seen = expect * total > 10
    # multinomial errors x1.5 for residual site correlations; 4.5 sigma over ~25 bins
    assert np.all(np.abs(n / total - expect)[seen] < 4.5 * 1.5 * sigma[seen])
    assert int(ds.hist_over) <= 5                       # nothing beyond u = 4: no exponential tail


def test_bounded_q_mean_field_tail_exponent_approaches_beta():
    u, p, _ = mean_field_fixed_point(stats.uniform(loc=1 - Q_MAX, scale=2 * Q_MAX - 1), N=2, u_max=12.0,
                                     n_u=2401, conv="direct")
    beta = beta_tail(2, Q_MAX)                            # 1.7095
    local = []
    for lo, hi in ((2.0, 4.0), (4.0, 7.0), (7.0, 11.0)):
        m = (u > lo) & (u < hi)
        local.append(np.polyfit(np.log(u[m]), np.log(-np.log(p[m])), 1)[0])
    assert local[0] > local[1] > local[2] > beta            # from above, monotonically
    assert local[2] - beta < 0.2
