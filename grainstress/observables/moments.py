"""Exactly mergeable statistics: moments (Chan et al. 1979) and counts.

Determinism across batch sizes and worker counts comes from *granules*:
realisations are cut into consecutive granules of ``GRANULE`` realisations
(the last one may be shorter), every backend reduces each granule on its
own, and granules are merged strictly in realisation order.  Any batch made
of whole granules therefore gives the same bits, whatever its size.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

GRANULE = 32


def granule_slices(n: int, granule: int = GRANULE) -> list[slice]:
    """Slices of consecutive granules covering range(n)."""
    return [slice(i, min(i + granule, n)) for i in range(0, n, granule)]


@dataclass
class Moments:
    """Count, mean and centred second moment M2 = Σ(x - mean)², element-wise.

    ``n`` broadcasts against ``mean``/``m2`` (often a scalar count per element).
    """

    n: np.ndarray
    mean: np.ndarray
    m2: np.ndarray

    @staticmethod
    def empty(shape) -> "Moments":
        return Moments(np.zeros(shape, np.int64), np.zeros(shape), np.zeros(shape))

    @staticmethod
    def of(x: np.ndarray, axes: tuple[int, ...]) -> "Moments":
        """Two-pass moments of float64 ``x`` over ``axes``."""
        x = np.asarray(x, dtype=np.float64)
        count = int(np.prod([x.shape[a] for a in axes]))
        mean = x.sum(axis=axes) / count
        d = x - np.expand_dims(mean, axes)
        m2 = (d * d).sum(axis=axes)
        return Moments(np.full(mean.shape, count, np.int64), mean, m2)

    def merge(self, other: "Moments") -> "Moments":
        """Chan's pairwise update: exact in count, stable in mean and M2."""
        na = self.n.astype(np.float64)
        nb = other.n.astype(np.float64)
        n = na + nb
        with np.errstate(invalid="ignore", divide="ignore"):
            delta = other.mean - self.mean
            mean = np.where(na == 0, other.mean, np.where(nb == 0, self.mean, self.mean + delta * (nb / n)))
            m2 = np.where(na == 0, other.m2, np.where(nb == 0, self.m2,
                                                       self.m2 + other.m2 + delta * delta * (na * nb / n)))
        return Moments(self.n + other.n, mean, m2)

    @property
    def var(self) -> np.ndarray:
        """Unbiased sample variance (NaN where n < 2)."""
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(self.n > 1, self.m2 / np.maximum(self.n - 1, 1), np.nan)

    @property
    def sem(self) -> np.ndarray:
        """Standard error of the mean, sqrt(var/n)."""
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.sqrt(self.var / self.n)


def fold(acc, parts: list):
    """Merge ``parts`` (granule summaries, in realisation order) into ``acc``, one by one."""
    for p in parts:
        acc = merge(acc, p)
    return acc


def merge(a, b):
    """Merge two summaries of the same observable (Moments, counts or dicts of them)."""
    if isinstance(a, Moments):
        return a.merge(b)
    if isinstance(a, dict):
        return {k: merge(a[k], b[k]) for k in a}
    return a + b  # integer counts add exactly
