"""Per-granule reductions of a batch, with a leading granule axis.

Every reduction here is written so that one granule's result does not
depend on how many granules share the array (the basis of batch-size
invariance): full granules are reshaped to (n_granules, GRANULE, ...) and
reduced over the trailing axes; a short last granule is reduced alone.
"""
from __future__ import annotations

import numpy as np

from grainstress.observables.moments import GRANULE, Moments


def split_granules(x: np.ndarray, granule: int = GRANULE) -> list[np.ndarray]:
    """Full granules as one (n_granules, granule, ...) view, then a short last granule as (1, k, ...)."""
    full = (x.shape[0] // granule) * granule
    parts = []
    if full:
        parts.append(x[:full].reshape((full // granule, granule) + x.shape[1:]))
    if full < x.shape[0]:
        parts.append(x[full:][None])
    return parts


def granule_moments(x: np.ndarray, site_axes: tuple[int, ...] = (), granule: int = GRANULE) -> Moments:
    """Moments over the realisations of each granule (and over ``site_axes`` of x).

    ``x`` has shape (batch, ...); ``site_axes`` index x's own axes (>= 1).
    Returns Moments of shape (n_granules, remaining axes...).
    """
    axes = (1,) + tuple(a + 1 for a in site_axes)
    parts = [Moments.of(p, axes) for p in split_granules(np.asarray(x, np.float64), granule)]
    return Moments(np.concatenate([p.n for p in parts]), np.concatenate([p.mean for p in parts]),
                   np.concatenate([p.m2 for p in parts]))


def granule_counts(x: np.ndarray, granule: int = GRANULE) -> np.ndarray:
    """Sum of integer counts over the realisations of each granule: (n_granules, ...)."""
    return np.concatenate([p.sum(axis=1) for p in split_granules(np.asarray(x, np.int64), granule)])


def n_granules(batch: int, granule: int = GRANULE) -> int:
    return -(-batch // granule)
