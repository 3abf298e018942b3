"""Error bars of the histogram P(u) from the spread between realisations (batch means).

The histogram ``hist_counts`` pools every site of every realisation.  The sites of one silo are
correlated (their weights share the q's above them), so √n of the pooled counts understates the
error of P(u).  Realisations are independent, and so are the granules of ``GRANULE`` = 32
consecutive realisations that every backend reduces on their own.  The runner therefore turns each
granule's counts into the fraction of its sites in each bin (``hist_frac``: one sample per
granule) before the merge tree takes them, and the tree accumulates their mean and spread over
granules exactly (Chan), like every other statistic.  The standard error of P(u) in a bin is

    sem(P_k) = sqrt(var_g(f_k) / n_g) / du,

with f_k a granule's fraction of sites in bin k (the under- and over-flow sites count in the
total), var_g its sample variance over the n_g granules and du the bin width: the batch-means
estimate with batches of one granule.  It needs n_g >= 2 (NaN otherwise).  With granules of equal
size the mean of f_k/du is the pooled ``hist_density`` itself.

A results file written before ``hist_frac`` existed has none, and a run resumed from it goes on
without it (its merge tree must stay one shape); :func:`hist_density_sem` is then ``None``.
"""
from __future__ import annotations

import numpy as np

from grainstress.observables.moments import Moments, stack

HIST_FRAC = "hist_frac"
"""State key of the per-granule bin fractions (dims ``hist_depth``, ``w_bin``)."""


def granule_fractions(counts: np.ndarray) -> Moments:
    """One sample per granule: its fraction of sites in each bin of u.

    ``counts``: (n_granules, hist_depth, bins + 2) integer counts, under-flow first and
    over-flow last (the ``hist_counts`` summary of a batch).  Returns Moments of shape
    (n_granules, hist_depth, bins) with n = 1 and m2 = 0 per granule.
    """
    c = np.asarray(counts, dtype=np.float64)
    total = c.sum(axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        frac = np.where(total > 0, c[..., 1:-1] / np.maximum(total, 1.0), 0.0)
    return Moments(np.ones(frac.shape, np.int64), frac, np.zeros_like(frac))


def add_granule_fractions(granules, tree=None):
    """A batch's granule summaries with ``hist_frac`` added (when they hold ``hist_counts``).

    ``granules``: a list of per-granule dicts or a stacked dict (:func:`moments.stack`);
    ``tree``: the :class:`MergeTree` they go into.  A tree resumed from a file without
    ``hist_frac`` keeps its shape: the summaries are then returned unchanged.
    """
    if not granules or (isinstance(granules, list) and not granules[0]):
        return granules
    if tree is not None and tree.nodes and HIST_FRAC not in tree.nodes[0][1]:
        return granules
    stacked = stack(granules)
    if "hist_counts" not in stacked:
        return granules
    return {**stacked, HIST_FRAC: granule_fractions(stacked["hist_counts"])}


def density_sem(frac: Moments, du: float) -> np.ndarray:
    """Between-granule standard error of P(u) (hist_depth, bins), in units of 1/u: sem(f)/du."""
    return np.asarray(frac.sem) / du


def hist_density_sem(res) -> np.ndarray | None:
    """The standard error of ``res.dataset.hist_density`` (hist_depth, w_bin) from the spread
    between granules of realisations; ``None`` when the results hold no ``hist_frac``."""
    frac = res.state.get(HIST_FRAC)
    if frac is None:
        return None
    return density_sem(frac, res.plan.hist_umax / res.plan.hist_bins)
