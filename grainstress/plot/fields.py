"""Figures of the averaged fields: the response G(x,t), the profile ⟨w⟩(d), the pressure profile
w(x) and the correlation C(x,t), each beside the model's theory curves where they exist.

Error bars are standard errors over realisations (``response_sem``, ``pressure_sem``,
``corr_sem``: each realisation contributes one value per site).  The profile's moments pool the
sites of a row, whose forces are correlated, so its figure shows the spread of w (±1 s.d.)
instead of an error bar.
"""
from __future__ import annotations

import numpy as np

from grainstress.formulae.lattice import row_shift
from grainstress.observables.layout import response_x
from grainstress.plot._axes import LEGEND, axes_for, need, results_of, title
from grainstress.plot.theory import theory_curves


def _at_depth(curves, d):
    return [c for c in curves if c.depth in (None, int(d))]


def _with_theory(ax, curves, d, colour, labelled: set) -> None:
    """Lines of the depth's colour; the legend names each theory once, in grey."""
    for c in _at_depth(curves, d):
        ax.plot(c.x, c.y, "-", color=colour, lw=1.0, alpha=0.9, gid="theory")
        if c.label not in labelled:
            ax.plot([], [], "-", color="0.35", lw=1.0, label=f"lines: {c.label}")
            labelled.add(c.label)


def _zoom(ax, x, g, frac=1e-3) -> None:
    """x limits around the sites where |g| exceeds ``frac`` of its maximum (all depths)."""
    big = np.abs(g) > frac * np.abs(g).max() if g.size and np.abs(g).max() > 0 else np.zeros(g.shape, bool)
    if big.any():
        lim = 1.1 * np.abs(x[big]).max() + 1.0
        ax.set_xlim(-lim, lim)


def response(results, ax=None, depths=None, theory: bool = True):
    """Draw the averaged response G(x,d) (eq. ``Q1``) at the response depths; returns the Axes.

    x: columns from the source (:func:`grainstress.observables.layout.response_x`); points: the
    mean over realisations, error bars ``response_sem``; sites the response never reaches (zero
    in every realisation up to rounding, below 1e-12 of the peak: e.g. the other sub-lattice) are
    left out.  Lines: the model's theory
    (e.g. the bare lattice kernel G0 of eq. ``Q2`` for the q-model).
    """
    res = results_of(results)
    ds = res.dataset
    need(ds, "response_mean", "response", "observe.response")
    ax = axes_for(ax)
    curves = theory_curves(res, "response") if theory else []
    labelled: set = set()
    xs, gs = [], []
    for d in ds.response_depth.values if depths is None else depths:
        x = response_x(res.plan, int(d))
        order = np.argsort(x)
        g = ds.response_mean.sel(response_depth=d).values[order]
        s = ds.response_sem.sel(response_depth=d).values[order]
        tiny = 1e-12 * np.abs(g).max()              # exact zeros up to the rounding of cancelling legs
        reach = (np.abs(g) > tiny) | (s > tiny)
        bars = ax.errorbar(x[order][reach], g[reach], yerr=s[reach], fmt="o", ms=2.5, lw=0.8, label=f"depth {int(d)}")
        _with_theory(ax, curves, d, bars[0].get_color(), labelled)
        xs.append(x[order][reach])
        gs.append(g[reach])
    _zoom(ax, np.concatenate(xs), np.concatenate(gs))
    ax.axhline(0.0, color="0.6", lw=0.5)
    ax.set_xlabel("x (columns from the source)")
    ax.set_ylabel("G(x, d) (per unit point force)")
    ax.legend(**LEGEND)
    title(ax, res, "averaged response to a point force")
    return ax


def profile(results, ax=None, theory: bool = True):
    """Draw the mean vertical force ⟨w⟩(d) at every depth, with its spread ±1 s.d.; returns the Axes.

    The band is sqrt(``profile_var``), the spread of w over the sites and realisations of a row
    (a property of the packing, not an error of the mean).  Line: ⟨w⟩ = d·w_g + mean overload,
    exact on periodic sides (conservation of the vertical force).
    """
    res = results_of(results)
    ds = res.dataset
    need(ds, "profile_mean", "profile", "observe.profile")
    ax = axes_for(ax)
    d = ds.depth.values
    m, sd = ds.profile_mean.values, np.sqrt(ds.profile_var.values)
    line, = ax.plot(d, m, "-", lw=1.6, label="⟨w⟩(d), simulation")
    ax.fill_between(d, m - sd, m + sd, color=line.get_color(), alpha=0.25, lw=0, label="±1 s.d. of w")
    for c in theory_curves(res, "profile") if theory else []:
        ax.plot(c.x, c.y, "k--", lw=1.0, label=c.label, gid="theory")
    ax.set_xlabel("depth d (rows)")
    ax.set_ylabel("w (grain weight)")
    ax.set_xlim(d[0], d[-1])
    ax.legend(**LEGEND)
    title(ax, res, "mean vertical force by depth")
    return ax


def pressure(results, ax=None, depths=None, theory: bool = True):
    """Draw the mean pressure profile w(x) at the pressure depths (e.g. under a pile); returns the Axes.

    x: columns from the pile (or bias) axis, x = i + s_d - x_c; points: the mean over realisations,
    error bars ``pressure_sem``.  Lines: the model's theory (e.g. eq. ``epe`` for Edwards'
    biased sandpile).
    """
    res = results_of(results)
    ds = res.dataset
    need(ds, "pressure_mean", "pressure profile", "observe.pressure = true")
    ax = axes_for(ax)
    plan = res.plan
    curves = theory_curves(res, "pressure") if theory else []
    labelled: set = set()
    xs, ms = [], []
    for d in ds.pressure_depth.values if depths is None else depths:
        x = np.arange(plan.width) + row_shift(plan.legs, int(d) - 1) - plan.pile_center
        m = ds.pressure_mean.sel(pressure_depth=d).values
        s = ds.pressure_sem.sel(pressure_depth=d).values
        bars = ax.errorbar(x, m, yerr=s, fmt="o", ms=2.5, lw=0.8, label=f"depth {int(d)}")
        _with_theory(ax, curves, d, bars[0].get_color(), labelled)
        xs.append(x)
        ms.append(m)
    _zoom(ax, np.concatenate(xs), np.concatenate(ms))
    ax.set_ylim(None, 1.3 * float(np.nanmax(np.concatenate(ms))))      # room for the legend
    ax.set_xlabel("x (columns from the pile axis)")
    ax.set_ylabel("⟨w⟩(x) (grain weight per site)")
    ax.legend(**LEGEND)
    title(ax, res, "pressure profile")
    return ax


def correlation(results, ax=None, depths=None, theory: bool = True):
    """Draw the connected correlation C(x,d)/⟨w⟩_d² against the lag x; returns the Axes.

    C = ⟨w(i)w(i+x)⟩ - ⟨w⟩² (``correlation``), normalised by the exact mean of the row
    (``plan.nominal_means``).  Error bars: sqrt(sem(a)² + (2 m̄ sem(m))²), the standard errors over
    realisations of a(x) = mean_i δw_i δw_{i+x} and of m = mean_i δw_i propagated to first order
    (C = ⟨a⟩ - ⟨m⟩²; their covariance is neglected).
    """
    res = results_of(results)
    ds = res.dataset
    need(ds, "correlation", "correlation", "observe.correlation")
    ax = axes_for(ax)
    curves = theory_curves(res, "correlation") if theory else []
    labelled: set = set()
    lag = ds.lag.values
    for d in ds.corr_depth.values if depths is None else depths:
        w2 = float(res.plan.nominal_means[int(d) - 1]) ** 2
        c = ds.correlation.sel(corr_depth=d).values
        m, sm = float(ds.corr_mean_mean.sel(corr_depth=d)), float(ds.corr_mean_sem.sel(corr_depth=d))
        err = np.sqrt(ds.corr_sem.sel(corr_depth=d).values ** 2 + (2.0 * m * sm) ** 2)
        bars = ax.errorbar(lag, c / w2, yerr=err / w2, fmt="o-", ms=3, lw=0.8, label=f"depth {int(d)}")
        _with_theory(ax, curves, d, bars[0].get_color(), labelled)
    ax.axhline(0.0, color="0.6", lw=0.5)
    ax.set_xlabel("lag x (columns)")
    ax.set_ylabel(r"$C(x, d)/\langle w\rangle_d^2$")
    ax.legend(**LEGEND)
    title(ax, res, "connected correlation of w")
    return ax
