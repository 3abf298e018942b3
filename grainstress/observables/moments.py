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


# -- a batch of granule summaries, stacked --------------------------------------------
# ``stacked`` maps each observable key to Moments (or integer counts) whose leading
# axis is the granule; kernels may return it instead of a list of per-granule dicts.

def stack(granules) -> dict:
    """A list of per-granule dicts -> one stacked dict (a stacked dict passes through)."""
    if isinstance(granules, dict):
        return granules
    out = {}
    for key, first in granules[0].items():
        if isinstance(first, Moments):
            out[key] = Moments(np.stack([np.broadcast_to(g[key].n, g[key].mean.shape) for g in granules]),
                               np.stack([g[key].mean for g in granules]), np.stack([g[key].m2 for g in granules]))
        else:
            out[key] = np.stack([g[key] for g in granules])
    return out


def n_stacked(stacked: dict) -> int:
    v = next(iter(stacked.values()))
    return (v.mean if isinstance(v, Moments) else v).shape[0]


def _take(stacked: dict, sel) -> dict:
    return {k: (Moments(np.broadcast_to(v.n, v.mean.shape)[sel], v.mean[sel], v.m2[sel])
                if isinstance(v, Moments) else v[sel]) for k, v in stacked.items()}


def _pairwise(stacked: dict) -> dict:
    """Merge granules (2j, 2j+1) for every j at once (Chan, element-wise): one tree level."""
    return {k: (_take({k: v}, np.s_[0::2])[k].merge(_take({k: v}, np.s_[1::2])[k])
                if isinstance(v, Moments) else v[0::2] + v[1::2]) for k, v in stacked.items()}


def blocks(g0: int, m: int) -> list[tuple[int, int]]:
    """The aligned blocks that granules g0 .. g0 + m - 1 are merged in, in order: ``(i, L)`` is the block of
    the 2^L granules [g0 + i, g0 + i + 2^L) (g0 + i a multiple of 2^L, each block the largest that is
    aligned and fits).  Every backend that pre-merges a batch merges these, each as a perfect binary
    tree (left before right at every level), so :meth:`MergeTree.extend` gets the bits of :meth:`MergeTree.push`."""
    out, i = [], 0
    while i < m:
        g = g0 + i
        L = 0
        while g % (2 << L) == 0 and (2 << L) <= m - i:
            L += 1
        out.append((i, L))
        i += 1 << L
    return out


def premerge(stacked: dict, g0: int) -> list[tuple[int, dict]]:
    """The host's merges of a stacked batch whose first granule is global granule ``g0``: one
    ``(L, node)`` per block of :func:`blocks`, merged level by level (vectorised Chan)."""
    nodes = []
    for i, L in blocks(g0, n_stacked(stacked)):
        block = _take(stacked, np.s_[i:i + (1 << L)])
        for _ in range(L):
            block = _pairwise(block)
        nodes.append((L, _take(block, 0)))
    return nodes


class MergeTree:
    """Granule summaries merged by a binary tree over their *global* granule index.

    Granule g is a leaf; aligned blocks [j·2^L, (j+1)·2^L) merge pairwise, left
    before right, and ``nodes`` holds the completed blocks like a binary counter
    of the number of granules seen.  The tree depends only on the granule
    indices, never on how granules were grouped into batches or workers, so
    results are bit-identical for any batch size; and an aligned block is merged
    level by level with vectorised Chan updates (log2 of the batch's granules
    steps instead of one Python step per granule).  ``nodes`` is the state a
    results file keeps for ``--resume``.
    """

    def __init__(self, nodes: list | None = None, count: int = 0):
        self.nodes: list[tuple[int, dict]] = list(nodes or [])   # (level, summary) oldest first
        self.count = count                                        # granules merged so far

    def push(self, granules, n: int | None = None) -> None:
        """Merge the next ``n`` granules (a list of dicts or a stacked dict), in order.

        A scene that observes nothing has empty summaries: only the count advances.
        """
        if not granules or (isinstance(granules, list) and not granules[0]):
            self.count += n if n is not None else len(granules)
            return
        stacked = stack(granules)
        m = n_stacked(stacked)
        self.extend(premerge(stacked, self.count), m)

    def extend(self, nodes: list[tuple[int, dict]], n: int) -> None:
        """Insert the pre-merged blocks ``nodes`` of the next ``n`` granules (:func:`premerge`'s output, or
        a kernel's device-side equivalent: the same merges in the same order), as :meth:`push` would.

        ``nodes`` empty: a scene that observes nothing; only the count advances.
        """
        if nodes:
            levels = [L for _, L in blocks(self.count, n)]
            if [L for L, _ in nodes] != levels:
                raise ValueError(f"pre-merged blocks of levels {[L for L, _ in nodes]} do not tile granules "
                                 f"{self.count}..{self.count + n - 1} (expected levels {levels})")
            for L, node in nodes:
                self._insert(L, node)
        self.count += n

    def _insert(self, level: int, node: dict) -> None:
        while self.nodes and self.nodes[-1][0] == level:
            node = merge(self.nodes.pop()[1], node)
            level += 1
        self.nodes.append((level, node))

    def result(self) -> dict:
        """All granules so far, merged: the completed blocks folded oldest first."""
        if not self.nodes:
            return {}
        acc = self.nodes[0][1]
        for _, node in self.nodes[1:]:
            acc = merge(acc, node)
        return acc
