"""Per-granule summaries of 2+1-D layers from per-realisation sums (the compiled backends' host side).

The Warp and Taichi kernels of the 2+1-D models reduce each row on the device to a few sums per
realisation; this module turns them into the granule summaries of
:class:`grainstress.backends.numpy.observe_layers.LayerObservers` (same keys, shapes and meaning),
summing over the realisations of each granule in realisation order:

* site moments from shifted sums S1 = Σ(w - c), S2 = Σ(w - c)² over ``sites`` grains per
  realisation: mean = c + S1/n, M2 = S2 - S1²/n (exact algebra; c the nominal <w>_d);
* per-realisation values (centroid, radial means, lag correlations): two-pass moments over the
  realisations of the granule (:func:`grainstress.observables.granules.granule_moments`).

Array shapes (B realisations, H rows): ``profile`` (2, H, B) of S1, S2; ``centroid`` (2, H, B) of
([x], [y]); ``hist_sums`` (2, hist depths, B) of the shifted sums of u - 1; ``hist_counts``
(granules, hist depths, bins + 2); ``response`` (mean, m2) each (granules, response depths, W, W);
``response_radial`` (response depths, radii, B); ``corr`` (corr depths, lags + 1, B): a(Δ) for the
half-disc lags of :func:`grainstress.observables.radial.lag_vectors`, then the mean δw.
"""
from __future__ import annotations

import numpy as np

from grainstress.observables import radial
from grainstress.observables.granules import granule_moments
from grainstress.observables.moments import GRANULE, Moments


def _shifted(S1: np.ndarray, S2: np.ndarray, shift: np.ndarray, sites: int) -> Moments:
    """Moments per granule from per-realisation shifted sums S1, S2 (..., B); shift (...,): (G, ...)."""
    B = S1.shape[-1]
    out = []
    for b0 in range(0, B, GRANULE):
        s1 = np.zeros(S1.shape[:-1])
        s2 = np.zeros(S1.shape[:-1])
        for b in range(b0, min(B, b0 + GRANULE)):
            s1 = s1 + S1[..., b]
            s2 = s2 + S2[..., b]
        n = float((min(B, b0 + GRANULE) - b0) * sites)
        out.append(Moments(np.full(s1.shape, int(n), np.int64), shift + s1 / n, np.maximum(s2 - s1 * s1 / n, 0.0)))
    return Moments(np.stack([m.n for m in out]), np.stack([m.mean for m in out]), np.stack([m.m2 for m in out]))


def layer_granules(plan, B: int, profile=None, centroid=None, hist_sums=None, hist_counts=None, response=None,
                   response_radial=None, corr=None) -> list[dict]:
    """The granule summaries of a batch of B realisations (module docstring for each array)."""
    sites = plan.width * plan.width
    table: dict = {}
    if profile is not None:
        table["profile"] = _shifted(profile[0], profile[1], np.asarray(plan.nominal_means), sites)
    if centroid is not None:
        c = np.moveaxis(centroid, -1, 0)                                   # (B, 2, H)
        table["centroid_xy"] = granule_moments(np.swapaxes(c, 1, 2))       # (G, H, 2)
        table["centroid_r2"] = granule_moments(c[:, 0] * c[:, 0] + c[:, 1] * c[:, 1])
    if hist_counts is not None:
        table["hist_counts"] = np.asarray(hist_counts, np.int64)
        table["hist_u"] = _shifted(hist_sums[0], hist_sums[1], np.ones(hist_sums.shape[1]), sites)
    if corr is not None:
        _, _, k = radial.lag_vectors(plan.lattice, plan.corr_max_lag)
        a = np.moveaxis(corr, -1, 0)                                       # (B, corr depths, lags + 1)
        c = np.stack([radial.radial_mean(a[:, d, :-1], k, plan.corr_max_lag + 1) for d in range(a.shape[1])], 1)
        table["corr_radial"] = granule_moments(c)
        table["corr_mean"] = granule_moments(a[:, :, -1])
    if response is not None:
        n = np.array([min(GRANULE, B - b0) for b0 in range(0, B, GRANULE)], np.int64)
        mean, m2 = response
        table["response_xy"] = Moments(np.broadcast_to(n.reshape(-1, 1, 1, 1), mean.shape).copy(), mean, m2)
        table["response_radial"] = granule_moments(np.moveaxis(response_radial, -1, 0))
    G = -(-B // GRANULE)
    return [{key: (v[i] if isinstance(v, np.ndarray) else Moments(v.n[i], v.mean[i], v.m2[i]))
             for key, v in table.items()} for i in range(G)]


def lag_pairs(plan) -> np.ndarray:
    """(lags,) the number of grain pairs of each half-disc lag vector: W² (periodic) or (W-|Δi|)(W-|Δj|)."""
    di, dj, _ = radial.lag_vectors(plan.lattice, plan.corr_max_lag)
    W = plan.width
    if plan.periodic:
        return np.full(len(di), float(W * W))
    return (W - np.abs(di)).astype(np.float64) * (W - np.abs(dj))
