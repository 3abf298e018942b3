"""Figures of a results file: P(w/<w>) at the histogram depths, with the Gamma law.

For uniform q with N legs the stationary distribution of u = w/<w> is the
Gamma law of parameter N (eq. ``exptail`` for N = 2), drawn as a dashed line.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np


def plot_histograms(res, path: str | Path) -> Path | None:
    """Save a log-linear plot of P(u) at every histogram depth; ``None`` if no histogram."""
    ds = res.dataset
    if "hist_density" not in ds:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from scipy import stats

    path = Path(path)
    fig, ax = plt.subplots(figsize=(6, 4.2), dpi=120)
    u = ds.w_bin.values
    du = float(u[1] - u[0]) if len(u) > 1 else 1.0
    floor = 1.0
    for d in ds.hist_depth.values:
        p = ds.hist_density.sel(hist_depth=d).values
        n = ds.hist_counts.sel(hist_depth=d).values
        total = float(ds.hist_counts.sel(hist_depth=d).sum() + ds.hist_under.sel(hist_depth=d)
                      + ds.hist_over.sel(hist_depth=d))
        err = np.sqrt(np.maximum(n, 1)) / (total * du)
        keep = n > 0
        lower = np.minimum(err, 0.9 * p)          # keep the lower bar above zero on the log axis
        ax.errorbar(u[keep], p[keep], yerr=[lower[keep], err[keep]], fmt="o", ms=2.5, lw=0.8,
                    label=f"depth {d}")
        floor = min(floor, float(p[keep].min())) if keep.any() else floor
    model = res.scene.model
    N = getattr(model, "legs", None)
    if model.kind == "q" and model.q.family == "uniform":
        uu = np.linspace(1e-3, u[-1] + du / 2, 400)
        ax.plot(uu, stats.gamma.pdf(uu, a=N, scale=1.0 / N), "k--", lw=1,
                label=f"Gamma law, N = {N} (eq. exptail)")
    ax.set_yscale("log")
    ax.set_ylim(floor / 3, None)
    ax.set_xlabel(r"$u = w/\langle w\rangle$")
    ax.set_ylabel(r"$P(u)$")
    what = f"q = {model.q.family}, N = {N}" if model.kind == "q" else f"model {model.kind}"
    ax.set_title(f"{res.scene.name}: {res.completed} realisations, {what}", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
