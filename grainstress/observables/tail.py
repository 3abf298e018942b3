"""Maximum-likelihood exponent β of a stretched-exponential tail, ln P(u) ≈ -(u/s)^β (eq. ``exptail``, section ``numerics``).

Model: above a threshold u_min the density is the normalised tail

    p(u | u >= u_min) = exp(-(u/s)^β) / Z,   Z = (s/β)·Γ(1/β)·Q(1/β, (u_min/s)^β)

(Q the regularised upper incomplete gamma function; y = (u/s)^β is then a
Gamma(1/β) variable truncated at y_min).  β and s are fitted together by
maximising the likelihood of

* :func:`fit_tail_samples`: the samples u >= u_min themselves, or
* :func:`fit_tail_counts`: the counts of a histogram whose bins lie above
  u_min (multinomial likelihood, bin k having probability
  [Q(1/β, y_k) - Q(1/β, y_{k+1})]/Q(1/β, y_min)), with an optional open
  last bin [u_max, ∞) for the over-flow count.

The error bars (``beta_err``, ``scale_err``) are the observed Fisher
information's (inverse Hessian of -ln L): right for independent samples.
Forces of one silo are correlated, so for simulations estimate the error
from the spread of independent sub-ensembles instead (see
``tests/characteristics/test_tail_exponent_td10.py``).

This is the tail exponent β of the paper; the damping coefficient β(k) of
eq. ``coeff2`` is another quantity (:func:`grainstress.theory.beta_damping`).

>>> import numpy as np
>>> u = sample_tail(20000, beta=1.6, scale=0.5, u_min=1.0, rng=np.random.default_rng(0))
>>> fit = fit_tail_samples(u, u_min=1.0)
>>> abs(fit.beta - 1.6) < 4 * fit.beta_err
True
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import optimize, special

__all__ = ["TailFit", "fit_tail_samples", "fit_tail_counts", "sample_tail", "tail_log_sf"]


@dataclass(frozen=True)
class TailFit:
    """Result of a tail fit: β ± beta_err, s ± scale_err, from ``n_tail`` samples above ``u_min``."""

    beta: float
    beta_err: float
    scale: float
    scale_err: float
    u_min: float
    n_tail: int
    loglik: float


def tail_log_sf(u, beta: float, scale: float) -> np.ndarray:
    """ln ∫_u^∞ exp(-(v/s)^β) dv = ln(s/β) + ln Γ(1/β) + ln Q(1/β, (u/s)^β), for u >= 0 (∞ gives -inf)."""
    a = 1.0 / beta
    u = np.asarray(u, dtype=np.float64)
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
        y = (u / scale) ** beta
        q = special.gammaincc(a, y)
        # Q underflows for large y: its asymptotic series, ln Q ≈ (a-1)ln y - y - ln Γ(a) + ln(1 + (a-1)/y)
        asym = (a - 1.0) * np.log(y) - y - special.gammaln(a) + np.log1p((a - 1.0) / np.maximum(y, 1.0))
        lq = np.where(q > 1e-300, np.log(np.maximum(q, 1e-300)), asym)
        lq = np.where(np.isinf(y), -np.inf, lq)
    return np.log(scale / beta) + special.gammaln(a) + lq


def _fit(nll, start, u_min: float, n: int, betas=(0.8, 1.5, 2.5)) -> TailFit:
    """Minimise nll(β, s) over (ln β, ln s) from a few starts (β in ``betas``, s = ``start``); errors from
    the Hessian in (β, s)."""
    def f(z):
        v = nll(np.exp(z[0]), np.exp(z[1]))
        return v if np.isfinite(v) else 1e300

    # β in [0.1, 20], s within e^±12 of the start
    bounds = [(np.log(0.1), np.log(20.0)), (np.log(start) - 12.0, np.log(start) + 12.0)]
    best = None
    for b0 in betas:                 # a few starts: β and s are strongly correlated along a ridge
        r = optimize.minimize(f, [np.log(b0), np.log(start)], method="L-BFGS-B", bounds=bounds,
                              options={"ftol": 1e-15, "gtol": 1e-10, "maxiter": 500})
        if best is None or r.fun < best.fun:
            best = r
    best = optimize.minimize(f, best.x, method="Nelder-Mead",       # polish along the ridge
                             options={"xatol": 1e-9, "fatol": 1e-12, "maxiter": 2000})
    beta, scale = np.exp(best.x)
    H = _hessian(lambda p: nll(p[0], p[1]), np.array([beta, scale]))
    try:
        cov = np.linalg.inv(H)
        err = np.sqrt(np.maximum(np.diag(cov), 0.0))
    except np.linalg.LinAlgError:
        err = np.array([np.nan, np.nan])
    return TailFit(float(beta), float(err[0]), float(scale), float(err[1]), float(u_min), int(n), float(-best.fun))


def _hessian(f, p: np.ndarray) -> np.ndarray:
    """Central-difference Hessian of f at p (relative steps 1e-4)."""
    h = 1e-4 * np.abs(p)
    H = np.empty((2, 2))
    for i in range(2):
        for j in range(2):
            ei, ej = np.eye(2)[i] * h[i], np.eye(2)[j] * h[j]
            H[i, j] = (f(p + ei + ej) - f(p + ei - ej) - f(p - ei + ej) + f(p - ei - ej)) / (4 * h[i] * h[j])
    return H


def fit_tail_samples(u, u_min: float) -> TailFit:
    """ML fit of the samples u >= u_min (the others are ignored)."""
    u = np.asarray(u, dtype=np.float64)
    u = u[np.isfinite(u) & (u >= u_min)]
    if u.size < 10:
        raise ValueError(f"fit_tail_samples: needs at least 10 samples above u_min = {u_min}, got {u.size}")

    def nll(beta, scale):
        return float(np.sum((u / scale) ** beta) + u.size * tail_log_sf(u_min, beta, scale))

    return _fit(nll, float(np.mean(u - u_min)) + 1e-3, u_min, u.size)


def fit_tail_counts(counts, edges, u_min: float, over: int = 0, near: TailFit | None = None) -> TailFit:
    """Binned ML fit: ``counts[k]`` samples in [edges[k], edges[k+1]), ``over`` in [edges[-1], ∞).

    Only the bins whose lower edge is >= u_min (to 1e-12) are used; u_min is moved up to the first
    such edge, which the result reports.  ``near``: a fit of similar counts (e.g. the pooled fit, when
    refitting jackknife sub-samples) to start from, instead of the three default starts.
    """
    counts = np.asarray(counts, dtype=np.float64)
    edges = np.asarray(edges, dtype=np.float64)
    if edges.size != counts.size + 1:
        raise ValueError(f"fit_tail_counts: needs len(edges) = len(counts) + 1, got {edges.size} and {counts.size}")
    k0 = int(np.searchsorted(edges, u_min - 1e-12))
    c = np.concatenate([counts[k0:], [float(over)]])
    e = np.concatenate([edges[k0:], [np.inf]])
    n = int(c.sum())
    if n < 10 or k0 >= counts.size:
        raise ValueError(f"fit_tail_counts: needs at least 10 counts above u_min = {u_min}, got {n}")
    lo = e[0]
    keep = c > 0

    def nll(beta, scale):
        ls = tail_log_sf(e, beta, scale)
        # ln P_k = ln(S_k - S_{k+1}) - ln S_0, S = survival integral (ls = ln S)
        with np.errstate(divide="ignore", invalid="ignore"):
            lp = ls[:-1] + np.log1p(-np.exp(np.minimum(ls[1:] - ls[:-1], 0.0))) - ls[0]
        return float(-np.sum(c[keep] * lp[keep]))

    mid = 0.5 * (e[:-1] + np.where(np.isfinite(e[1:]), e[1:], e[:-1] + (e[1] - e[0] if e.size > 2 else 1.0)))
    start = float(np.sum(c * (mid - lo)) / max(n, 1)) + 1e-3
    if near is not None:
        return _fit(nll, near.scale, float(lo), n, betas=(near.beta,))
    return _fit(nll, start, float(lo), n)


def sample_tail(n: int, beta: float, scale: float, u_min: float, rng: np.random.Generator) -> np.ndarray:
    """n exact draws from p(u | u >= u_min) ∝ exp(-(u/s)^β): y = (u/s)^β ~ Gamma(1/β) truncated at y_min."""
    a = 1.0 / beta
    q_min = special.gammaincc(a, (u_min / scale) ** beta)
    y = special.gammainccinv(a, rng.uniform(0.0, 1.0, n) * q_min)
    return scale * y ** (1.0 / beta)
