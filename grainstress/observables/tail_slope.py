"""The local tail exponent β_loc(u) of a histogram of u = w/<w>, with errors from independent batches.

Section 2.1 (after eq. ``recu``): with every q <= q_max < 1 the fixed point has a tail faster than
exponential, ln P*(w) ~ -w^β with β = ln N / ln(N q_max) (:func:`grainstress.theory.beta_tail`).  That
is a statement about u -> ∞; at finite u a distribution S(u) = P(U > u) ~ A u^γ exp(-c u^β) has the
local exponent

    β_loc(u) = d ln(-ln S) / d ln u  =  β + O(1 / ln S),

which tends to β only logarithmically in S.  This module measures β_loc from histogram counts:

* :func:`survival`: S at the bin edges from the counts (exact at the edges, whatever the bin width:
  S(u_k) is the fraction of sites at or above edge k, the over-flow included);
* :func:`local_slopes`: on each window [a, b) of u, the least-squares slope of ln(-ln S) against ln u
  over the edges inside it (``"survival"``), or of ln(-ln P) over ``sub`` equal sub-bins of the
  density P (``"density"``);
* :func:`jackknife_slopes`: the same from the counts of K independent batches (disjoint sets of
  realisations), with the delete-one-batch jackknife standard error.  The sites of one silo are
  correlated (they share the q's above them), so √n of pooled counts would understate the error; the
  batches are independent.

Shapes: ``counts`` (..., bins + 2) in the ``hist_counts`` layout (under-flow first, over-flow last);
edges (bins + 1,) = linspace(0, u_max, bins + 1); windows (n_w, 2).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["survival", "log_windows", "local_slopes", "jackknife_slopes", "jackknife_error", "SlopeTable"]


def survival(counts) -> np.ndarray:
    """S(u_k) = P(U >= u_k) at the edges u_0 = 0 .. u_bins = u_max: (..., bins + 1), from ``counts``
    (..., bins + 2) (under-flow, bins, over-flow).  NaN where a histogram holds no site."""
    c = np.asarray(counts, dtype=np.float64)
    tail = np.cumsum(c[..., :0:-1], axis=-1)[..., ::-1]      # sites in bins k.. plus the over-flow
    total = c.sum(axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(total > 0, tail / total, np.nan)


def log_windows(u_lo: float, u_hi: float, width: float = 0.1) -> np.ndarray:
    """Adjacent windows [a, b) of equal width ``width`` in ln u from ``u_lo`` up to ``u_hi``: (n_w, 2)."""
    n = int(np.floor(np.log(u_hi / u_lo) / width + 1e-9))
    a = u_lo * np.exp(width * np.arange(n + 1))
    return np.stack([a[:-1], a[1:]], axis=1)


def _fit_slope(x, y, axis=-1):
    """Least-squares slope of y against x along ``axis`` (NaN where any y is not finite)."""
    xm = x - x.mean()
    with np.errstate(invalid="ignore"):
        return (xm * (y - y.mean(axis=axis, keepdims=True))).sum(axis=axis) / (xm ** 2).sum()


def local_slopes(counts, u_max: float, windows, kind: str = "survival", sub: int = 4) -> np.ndarray:
    """β_loc on each window, (..., n_w): ``kind = "survival"``: slope of ln(-ln S) vs ln u over the bin
    edges in [a, b]; ``"density"``: slope of ln(-ln P) vs ln u at the centres of ``sub`` equal groups
    of the bins in [a, b) (P = their count / (total x width); a window whose width is not ``sub``
    whole bins is cut to the nearest).  NaN where a window has fewer than 3 edges (2 groups), or where
    S or P is 0 or >= 1 at a point of it."""
    c = np.asarray(counts, dtype=np.float64)
    bins = c.shape[-1] - 2
    du = u_max / bins
    edges = np.arange(bins + 1) * du
    S = survival(c) if kind == "survival" else None
    total = c.sum(axis=-1)
    out = np.full(c.shape[:-1] + (len(windows),), np.nan)
    for i, (a, b) in enumerate(np.asarray(windows, dtype=float)):
        k0 = max(1, int(np.ceil(a / du - 1e-9)))
        k1 = min(bins, int(np.floor(b / du + 1e-9)))
        with np.errstate(divide="ignore", invalid="ignore"):
            if kind == "survival":
                if k1 - k0 < 2:
                    continue
                x = np.log(edges[k0:k1 + 1])
                y = np.log(-np.log(S[..., k0:k1 + 1]))
            elif kind == "density":
                per = (k1 - k0) // sub
                if per < 1 or sub < 2:
                    continue
                g = c[..., 1 + k0:1 + k0 + per * sub].reshape(c.shape[:-1] + (sub, per)).sum(-1)
                P = g / (total[..., None] * per * du)
                x = np.log(edges[k0] + (np.arange(sub) + 0.5) * per * du)
                y = np.log(-np.log(P))
            else:
                raise ValueError(f"kind: 'survival' or 'density', got {kind!r}")
        out[..., i] = _fit_slope(x, y)
    return out


@dataclass(frozen=True)
class SlopeTable:
    """β_loc over ``windows`` (n_w, 2): the estimate from the pooled batches, its delete-one-batch jackknife
    standard error (NaN where any leave-one-out estimate is undefined), the pooled sites above each window's
    upper edge and S there, and the K leave-one-batch-out estimates ``loo`` (K, n_w) (for the jackknife of a
    quantity derived from several tables of the same batches)."""

    windows: np.ndarray
    beta: np.ndarray
    err: np.ndarray
    tail_sites: np.ndarray
    S_hi: np.ndarray
    loo: np.ndarray

    def usable(self, min_sites: float = 100.0) -> np.ndarray:
        """Windows with a finite error and at least ``min_sites`` pooled sites beyond them."""
        return np.isfinite(self.err) & (self.tail_sites >= min_sites)


def jackknife_slopes(batch_counts, u_max: float, windows, kind: str = "survival", sub: int = 4) -> SlopeTable:
    """β_loc of the pooled counts of K independent batches ``batch_counts`` (K, bins + 2) with the
    delete-one-batch jackknife error sqrt((K-1)/K Σ_g (θ_(-g) - mean θ_(-·))²)."""
    bc = np.asarray(batch_counts, dtype=np.float64)
    K = bc.shape[0]
    pooled = bc.sum(0)
    beta = local_slopes(pooled, u_max, windows, kind, sub)
    loo = local_slopes(pooled[None, :] - bc, u_max, windows, kind, sub)         # (K, n_w)
    err = jackknife_error(loo)
    bins = bc.shape[-1] - 2
    du = u_max / bins
    k1 = np.minimum(bins, np.floor(np.asarray(windows)[:, 1] / du + 1e-9).astype(int))
    S = survival(pooled)
    return SlopeTable(np.asarray(windows, dtype=float), beta, err, S[k1] * pooled.sum(), S[k1], loo)


def jackknife_error(loo) -> np.ndarray:
    """Delete-one jackknife standard error from the K leave-one-out estimates ``loo`` (K, ...):
    sqrt((K-1)/K Σ_g (θ_(-g) - mean θ_(-·))²); NaN with K < 2 or where any of them is NaN."""
    loo = np.asarray(loo, dtype=np.float64)
    K = loo.shape[0]
    if K < 2:
        return np.full(loo.shape[1:], np.nan)
    with np.errstate(invalid="ignore"):
        return np.sqrt((K - 1) / K * ((loo - loo.mean(0)) ** 2).sum(0))
