"""P(u), u = w/⟨w⟩_d, at the histogram depths, with its between-realisation error bars and theory.

The error bar of each bin is ``hist_density_sem``: the spread of the bin's fraction of sites
between granules of 32 realisations (:mod:`grainstress.observables.histogram`), not √n of the
counts pooled over the correlated sites of a silo.  A file written before that variable existed,
or a run of a single granule, gets no error bars (the legend says so).
"""
from __future__ import annotations

import numpy as np

from grainstress.plot._axes import LEGEND, axes_for, need, results_of, title
from grainstress.plot.theory import theory_curves


def histogram(results, ax=None, depths=None, theory: bool = True):
    """Draw P(u) on a log axis at every histogram depth (or at ``depths``); returns the Axes.

    ``results``: a :class:`~grainstress.results.Results` or the path of a results file.  Points:
    ``hist_density`` (1/u), bins with no count left out; error bars: ``hist_density_sem``, the
    standard error from the spread between granules of realisations.  Dashed: the model's theory
    curves (e.g. the Gamma law of eq. ``exptail`` for uniform q), through the model registry.
    """
    res = results_of(results)
    ds = res.dataset
    need(ds, "hist_density", "histogram", "observe.histogram")
    ax = axes_for(ax)
    u = ds.w_bin.values
    sem = ds.get("hist_density_sem")
    floor = np.inf
    for d in ds.hist_depth.values if depths is None else depths:
        p = ds.hist_density.sel(hist_depth=d).values
        keep = ds.hist_counts.sel(hist_depth=d).values > 0
        err = None if sem is None else sem.sel(hist_depth=d).values[keep]
        ax.errorbar(u[keep], p[keep], yerr=err, fmt="o", ms=3, lw=0.9, capsize=0, label=f"depth {int(d)}")
        if keep.any():
            floor = min(floor, float(p[keep].min()))
    if theory:
        for c in theory_curves(res, "histogram"):
            ax.plot(c.x, c.y, "k--", lw=1.1, label=c.label, gid="theory")
    ax.set_yscale("log")
    if np.isfinite(floor):
        ax.set_ylim(floor / 3.0, None)
    ax.set_xlim(0.0, float(u[-1] + (u[1] - u[0] if u.size > 1 else 0.0) / 2))
    ax.set_xlabel(r"$u = w/\langle w\rangle_d$")
    ax.set_ylabel(r"$P(u)$")
    if sem is None:
        note = "no error bars (file predates the between-realisation error)"
    elif not np.isfinite(sem.values).any():
        note = "no error bars (they need 2 granules of 32 realisations)"
    else:
        note = "error bars: s.e. between realisations"
    ax.legend(title=note, title_fontsize=8, **LEGEND)
    title(ax, res, "P(u) at the histogram depths")
    return ax
