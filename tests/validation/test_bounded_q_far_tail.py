"""Section 2.1: the far tail of bounded q (q <= q_max = 0.8, N = 2), where ln P ~ -w^β with
β = ln N / ln(N q_max) = 1.47 only as w -> ∞.

The benchmark ``benchmarks/far_tail.py`` measures the local exponent β_loc(u) = d ln(-ln S)/d ln u of
S(u) = P(U > u) on windows of 0.1 in ln u at depths d/4, d/2, d of a 64-column periodic silo, and its
d -> ∞ extrapolation β_∞ through β_loc(d) = β_∞ + b/√d; every error is the delete-one jackknife over
16 independent groups of realisations.  "t" below is the Bonferroni quantile of Student's t with 15
degrees of freedom at α = 1e-3 over the windows compared (the project's level for comparisons).

CI size (2^21 sites at d = 256, about 5 s of simulation), on every window with >= 100 sites beyond it:

* β_loc falls with depth, from above, by more than 3 combined errors where S > 1e-2 (the finite-depth
  narrowing of P(u), ∝ 1/√d: the uniform top row's zero variance decays diffusively), and the deepest
  histogram is still more than 5 errors above the mean field there: the extrapolation is needed;
* the mean-field fixed point's β_loc on the same window (eq. ``recu``, deterministic) is bracketed:
  β_∞ - t·err < mean field < β_loc(d) + t·err.  At these depths the bias falls more slowly than 1/√d
  (the uniform-q variance bias does too: test_exptail_gamma_law.py), so the 1/√d line overshoots;
* β_∞ equals the mean field within t·err + 0.04.  The 0.04 is the fit's neglected next order: on the
  2^24-site CPU run (benchmarks/RESULTS.md §4c) β_∞ lies 0.01-0.04 below the mean field on the windows
  with S > 2e-3, and an extrapolation from depths 256..1024 lies within 0.02 of it;
* the mean field's own β_loc falls monotonically toward β and is still above 1.7 at S = 1e-9 (the
  issue's point: the asymptote needs S far below what any simulation reaches).

``--full`` (GPU size: 1.0e10 sites at d = 256; about 10 s on an H100; skipped without CUDA, where it
would take hours): the bracket holds down to S ~ 1e-8, and β_∞ moves toward 1.47: on the farthest
window where its error is below 0.05 (S < 1e-5 beyond it at this size) it lies below its value on
[1.53, 1.69) by more than 5 combined errors, and no window is below 1.47 by more than t errors.
"""
import numpy as np
import pytest
from scipy import stats

from benchmarks import far_tail
from grainstress.backends.select import cuda_present
from grainstress.theory import beta_tail

NEXT_ORDER = 0.04      # allowance for the O(1/d) term of the d -> ∞ extrapolation (see the docstring)


def case(size):
    doc = far_tail.run(size, out=None, cases=[(2, 0.8)], figure=False, warmup=False)
    return doc["cases"][0]


def arrays(c):
    a = c["analysis"]
    deep = a["depth"][str(max(c["depths"]))]
    ok = np.asarray(a["inf_usable"], dtype=bool)
    get = lambda d, k: np.asarray(d[k], dtype=float)      # noqa: E731
    return a, deep, ok, get


def check_bracket(c):
    a, deep, ok, get = arrays(c)
    n = int(ok.sum())
    assert n >= 5, n
    t = stats.t.ppf(1 - 1e-3 / (2 * n), c["groups"] - 1)
    inf, err, mf = get(a, "inf_S")[ok], get(a, "inf_err_S")[ok], get(a, "mf_S")[ok]
    d, derr = get(deep, "beta_S")[ok], get(deep, "err_S")[ok]
    assert np.all(inf - t * err < mf), np.c_[inf, err, mf]
    assert np.all(mf < d + t * derr), np.c_[d, derr, mf]
    return t


def test_local_slope_falls_with_depth_and_extrapolates_to_the_mean_field():
    c = case("ci")
    t = check_bracket(c)
    a, deep, ok, get = arrays(c)
    inf, err, mf = get(a, "inf_S")[ok], get(a, "inf_err_S")[ok], get(a, "mf_S")[ok]
    assert np.all(np.abs(inf - mf) < t * err + NEXT_ORDER), np.c_[inf, err, mf]
    d4, d2, d1 = (a["depth"][str(d)] for d in sorted(c["depths"]))
    big = get(d1, "S_hi") > 1e-2
    assert big.sum() >= 3
    for shallow, deeper in ((d4, d2), (d2, d1)):
        diff = (get(shallow, "beta_S") - get(deeper, "beta_S"))[big]
        e = np.hypot(get(shallow, "err_S"), get(deeper, "err_S"))[big]
        assert np.all(diff > 3 * e), np.c_[diff, e]
    gap = (get(d1, "beta_S") - get(a, "mf_S"))[big]
    assert np.all(gap > 5 * get(d1, "err_S")[big]), gap
    # the mean field's own local exponent: monotone toward β from above, slowly
    mfc = c["mean_field"]
    S, b = np.asarray(mfc["S"]), np.asarray(mfc["beta_loc"])
    sel = (S < 1e-2) & (S > 1e-30)
    assert np.all(np.diff(b[sel]) < 0) and np.all(b[sel] > a["beta"])
    assert a["beta"] == pytest.approx(beta_tail(2, 0.8)) == pytest.approx(1.4748, abs=1e-4)
    assert np.interp(9.0, -np.log10(S), b) > 1.7


@pytest.mark.slow
@pytest.mark.skipif(not cuda_present(), reason="GPU size: 2.6e12 site-updates (hours on a CPU)")
def test_far_tail_moves_toward_beta(full):
    if not full:
        pytest.skip("GPU size: runs with --full")
    c = case("gpu")
    t = check_bracket(c)
    a, deep, ok, get = arrays(c)
    S, inf, err = get(deep, "S_hi"), get(a, "inf_S"), get(a, "inf_err_S")
    sharp = np.where(ok & (err < 0.05))[0]
    far = sharp[-1]
    near = int(np.argmin(np.abs(np.asarray(a["windows"])[:, 0] - 1.53)))
    assert S[far] < 1e-5, S[far]
    assert inf[near] - inf[far] > 5 * np.hypot(err[near], err[far]), (inf[near], inf[far])
    assert np.all(inf[ok] > a["beta"] - t * err[ok]), inf[ok]
