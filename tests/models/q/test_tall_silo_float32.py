"""Tall silos in float32: 10^5 rows of the q-model stay finite and conserve weight (eq. ``liudiscret``).

With periodic sides <w>(d) = d·w_g exactly; in float32 each row adds a
rounding error.  A grain emits exactly what it holds up to one rounding (the
last leg takes the remainder) and each child sums N + 1 terms, so a row total
carries a relative error <= (N + 2)·eps (``test_weight_conservation``); the
errors of successive rows are independent and unbiased, so after d rows the
relative error of <w>(d) is bounded by (N + 2)·eps·√d (a random walk of d
steps of that size, relative to a total that grows like d, is smaller
still).  At d = 10^5 that bound is 1.5 × 10^-4; measured (benchmarks/accuracy,
``conservation``): 2 × 10^-7.  The test asserts the bound at every depth and
that the histogram of u = w/<w> at the bottom is finite and holds every site.
"""
import numpy as np

import grainstress

EPS32 = 2.0 ** -23
H, W, R, N = 100_000, 64, 32, 2


def test_1e5_rows_in_float32_conserve_weight_within_the_random_walk_bound():
    sc = grainstress.Scene.from_dict({
        "silo": {"width": W, "height": H}, "model": {"legs": N, "q": {"family": "uniform"}},
        "ensemble": {"realisations": R, "seed": 3},
        "observe": {"depths": [H], "histogram": {"bins": 40, "u_max": 4.0}, "profile": True},
        "run": {"backend": "auto", "device": "cpu", "precision": "float32"}})
    ds = grainstress.run(sc).dataset
    d = ds.depth.values.astype(np.float64)
    rel = np.abs(ds.profile_mean.values - d) / d
    assert np.isfinite(rel).all()
    assert (rel <= (N + 2) * EPS32 * np.sqrt(d)).all(), float((rel / np.sqrt(d)).max() / EPS32)
    counts = np.concatenate([ds.hist_under.values, ds.hist_counts.values.ravel(), ds.hist_over.values])
    assert counts.sum() == W * R
