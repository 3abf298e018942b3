"""Is a force histogram stationary with depth?  Per-granule statistics of the characteristics network's
restarts (section ``numerics``: "the numerical histograms do reach a stationary limit"; issue 17).

Input: the granule summaries of a kernel's batches (``BatchResult.granules``: one dict per granule of 32
realisations) of a scene observing ``profile`` (F_t at every generation) and ``histogram`` (counts of
u = F_t/<F_t>_d at the depths of some windows).  Everything here is plain arrays, so the benchmark
(``python -m benchmarks.characteristics --table``), the report and the tests share one definition:

* var(u) at generation d: the variance of F_t over the points and realisations of the generation,
  over its measured mean squared, var(F_t)/<F_t>² (dimensionless; for a conservative restart <F_t> is
  d·w_g exactly, for ``restart = "nearest"`` it is not, and u is taken relative to the measured mean);
* a *window* is the n_D generations ending at a given one (one restart cycle, so that the phase within
  the cycle is averaged); var(u) of a window is the mean of var(u) over its generations;
* the drift exponent α = ln(v2/v1)/ln(t2/t1) between two windows ending at depths t1 < t2 (α = 0:
  stationary; α > 0: still broadening);
* the negative fraction of a window: points with F_t < 0 over all its points (the histogram's
  under-flow bin);
* β: the maximum-likelihood exponent of ln P(u) ≈ -(u/s)^β over u >= u_min
  (:func:`grainstress.observables.tail.fit_tail_counts`, binned, with the over-flow as an open bin), on
  the window's pooled counts; bin edges rescaled by the window's <F_t>/nominal ratio so that u is
  relative to the measured mean.

Error bars: delete-one-group jackknife over ``groups`` contiguous groups of granules (independent
sub-ensembles of realisations), never the Fisher error of pooled, correlated sites.  Shapes: G granules,
H generations (depth d = 1..H is index d - 1), B histogram bins.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from grainstress.observables.tail import fit_tail_counts

__all__ = ["Granules", "jackknife", "window_generations", "restart_statistics"]


@dataclass(frozen=True)
class Granules:
    """Per-granule arrays: ``n``, ``s1`` (Σ F_t), ``m2`` (Σ (F_t - mean)²) of shape (G, H) and the histogram
    ``counts`` (G, n_hist_depths, B + 2) (under-flow, bins, over-flow) at ``hist_depths``."""

    n: np.ndarray
    s1: np.ndarray
    m2: np.ndarray
    counts: np.ndarray
    hist_depths: tuple

    @staticmethod
    def from_batches(granules: list[dict], hist_depths) -> "Granules":
        """From the concatenated ``BatchResult.granules`` of a run (keys ``profile`` and ``hist_counts``)."""
        n = np.stack([np.broadcast_to(g["profile"].n, g["profile"].mean.shape) for g in granules]).astype(float)
        mean = np.stack([g["profile"].mean for g in granules])
        m2 = np.stack([g["profile"].m2 for g in granules])
        counts = np.stack([np.asarray(g["hist_counts"], dtype=np.int64) for g in granules])
        return Granules(n, n * mean, m2, counts, tuple(hist_depths))

    def pooled(self, idx) -> tuple[np.ndarray, np.ndarray]:
        """(mean, variance) of F_t per generation over the granules ``idx`` (exact merge of the moments)."""
        n, s1 = self.n[idx].sum(0), self.s1[idx].sum(0)
        mean = s1 / n
        m2 = self.m2[idx].sum(0) + (self.n[idx] * (self.s1[idx] / self.n[idx] - mean) ** 2).sum(0)
        return mean, m2 / n


def window_generations(end: int, n_d: int) -> list[int]:
    """The depths of the window ending at depth ``end``: the n_D generations end - n_D + 1 ... end."""
    return list(range(max(1, end - n_d + 1), end + 1))


def jackknife(estimate, n_items: int, groups: int = 16) -> tuple[float, float]:
    """(estimate over all items, delete-one-group jackknife standard error) of ``estimate(indices)``;
    items cut into ``min(groups, n_items)`` contiguous groups.  The error is NaN with fewer than 2 groups
    or when a leave-one-out estimate is not finite."""
    full = estimate(np.arange(n_items))
    k = min(groups, n_items)
    if k < 2:
        return float(full), float("nan")
    parts = np.array_split(np.arange(n_items), k)
    loo = np.array([estimate(np.setdiff1d(np.arange(n_items), p)) for p in parts], dtype=float)
    if not np.all(np.isfinite(loo)):
        return float(full), float("nan")
    return float(full), float(np.sqrt((k - 1) / k * np.sum((loo - loo.mean()) ** 2)))


def restart_statistics(gr: Granules, *, n_d: int, windows, generation_depth: float, nominal_means,
                       edges, u_mins=(1.5, 2.0), groups: int = 16, min_tail: int = 500) -> dict:
    """The stationarity table's numbers for one run: per window ending at depth (generation) w,

    ``var_u`` (value, error), ``negative`` (value, error), ``beta_<u_min>`` (value, error; the error on the
    deepest window only, NaN on the others) or None when fewer than ``min_tail`` counts lie above u_min (or
    the fit fails); and ``alpha`` (value, error), the
    drift exponent between the last two windows; ``profile`` the pooled var(u) at every generation.
    ``generation_depth``: a per generation (the window's depth is w·a/(2c0)); ``nominal_means``: the
    plan's <F_t> per depth (the histogram's normalisation); ``edges``: the histogram's B + 1 bin edges.
    """
    G = gr.n.shape[0]
    nominal = np.asarray(nominal_means, dtype=float)
    hd = list(gr.hist_depths)
    edges = np.asarray(edges, dtype=float)

    def var_u(idx, depths):
        mean, var = gr.pooled(idx)
        sel = np.asarray(depths) - 1
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            return float(np.mean(var[sel] / mean[sel] ** 2))

    def window_counts(idx, depths):
        return gr.counts[idx][:, [hd.index(d) for d in depths]].sum(axis=(0, 1))

    def negative(idx, depths):
        c = window_counts(idx, depths)
        return float(c[0] / c.sum())

    def beta_fit(idx, depths, u_min, near=None):
        """The tail fit of the window's counts over granules ``idx``, or None (too few counts, no fit)."""
        c = window_counts(idx, depths)
        mean, _ = gr.pooled(idx)
        sel = np.asarray(depths) - 1
        ratio = float(np.mean(mean[sel] / nominal[sel]))          # u_nominal = ratio * u_measured
        if not np.isfinite(ratio) or ratio <= 0:
            return None
        e = edges / ratio
        k0 = int(np.searchsorted(e, u_min - 1e-12))
        if c[1:-1][k0:].sum() + c[-1] < min_tail:
            return None
        try:
            return fit_tail_counts(c[1:-1], e, u_min, over=int(c[-1]), near=near)
        except ValueError:
            return None

    def beta(idx, depths, u_min, near):
        fit = beta_fit(idx, depths, u_min, near)
        return float("nan") if fit is None else fit.beta

    out = {"windows": [], "profile": None}
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        mean, var = gr.pooled(np.arange(G))
        out["profile"] = var / mean ** 2
    vals = []
    for w in windows:
        depths = window_generations(w, n_d)
        row = {"generation": int(w), "depth_a": w * generation_depth,
               "var_u": jackknife(lambda i: var_u(i, depths), G, groups),
               "negative": jackknife(lambda i: negative(i, depths), G, groups)}
        for u in u_mins:                                 # with an error bar on the deepest window only
            fit = beta_fit(np.arange(G), depths, u)
            if fit is None:
                row[f"beta_{u:g}"] = None
            elif w == windows[-1]:                        # sub-samples refitted from the pooled optimum
                row[f"beta_{u:g}"] = jackknife(lambda i: beta(i, depths, u, near=fit), G, groups)
            else:
                row[f"beta_{u:g}"] = (fit.beta, float("nan"))
        out["windows"].append(row)
        vals.append(depths)
    if len(windows) >= 2:
        (w1, d1), (w2, d2) = (windows[-2], vals[-2]), (windows[-1], vals[-1])

        def alpha(idx):
            return float(np.log(var_u(idx, d2) / var_u(idx, d1)) / np.log(w2 / w1))
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            out["alpha"] = jackknife(alpha, G, groups)
    return out
