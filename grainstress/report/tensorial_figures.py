"""Section 5 figures from tensorial simulations: ``green`` and ``histo3leg``.

``green``: the random symmetric model (eq. ``RW``, c0 = 0.6, uniform noise
σ = 0.3 constant over blocks of 16 rows (``corr_rows``; the paper's ℓ_t = 3(16 - 1)/4 = 11.25,
NOTES reading 21) — with noise redrawn on every row the
lattice average is exactly the bare response, the Itô argument of eq. ``Q2``
again, so a finite ℓ_t is needed for the average to feel the disorder).
``histo3leg``: the three-leg model with p uniform on [0, p_M], p_M = 1 and
0.5; histograms of the vertical force with the negative values removed.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from grainstress import run
from grainstress.observables.layout import response_x
from grainstress.report.figure import Figure, axes, save, scene


def green(size: str, out: Path) -> Figure:
    s = scene("green", size, {"ensemble.realisations": 5000})
    R, H = s.ensemble.realisations, s.silo.height
    res = run(s)
    ds = res.dataset
    x = response_x(res.plan, H)
    # with d_t = d_x = 1 the emission couples only sites of one parity (the staggered
    # sub-lattice of lattice-schemes.md): plot the sub-lattice the source lives on
    order = np.argsort(x)
    order = order[(np.round(x[order]).astype(int) + (H - 1)) % 2 == 0]
    x = x[order]
    avg = ds.response_mean.sel(response_depth=H).values[order]
    sem = ds.response_sem.sel(response_depth=H).values[order]
    one = ds.response_samples.isel(sample=0).sel(response_depth=H).values[order]
    c0t = 0.6 * (H - 1)
    fig, ax = axes()
    a = ax[0, 0]
    a.plot(x, one, "-", lw=0.6, color="0.55", label="one realisation")
    a.errorbar(x, avg, yerr=sem, fmt="o-", ms=2, lw=0.8, label=f"average of {R}")
    for s_ in (-1, 1):
        a.axvline(s_ * c0t, color="k", lw=0.5, ls="--")
    a.axhline(0, color="k", lw=0.4)
    a.set_xlabel("x (columns)")
    a.set_ylabel(f"R(x, t={H - 1})")
    a.set_xlim(-1.5 * c0t, 1.5 * c0t)
    a.legend(fontsize=8, title="dashed: bare cone ±c0 t", title_fontsize=8)
    path = save(fig, out / "green.png")
    return Figure("green", path, f"Response of the random symmetric model (c0 = 0.6, σ = 0.3 constant over "
                  f"blocks of 16 rows, i.e. ℓ_t = 11.25 in the paper's units), "
                  f"averaged over {R} realisations (points) and for one realisation (grey). Both take negative "
                  "values; the averaged peaks sit inside the bare cone ±c0·t (c_R < c0).",
                  {"x": x, "average": avg, "sem": sem, "single": one, "c0t": np.array(c0t),
                   "cone_speed": np.array(float(ds.cone_speed.sel(depth=H))),
                   "cone_speed_sem": np.array(float(ds.cone_speed_sem.sel(depth=H)))})


def histo3leg(size: str, out: Path) -> Figure:
    """P(σzz/<σzz>) of the three-leg model with the negative forces removed, at p_M = 1 and 0.5.

    Error bars: the between-realisation standard error (``hist_density_sem``, granules of 32
    realisations) rescaled like P to the sites with w >= 0.  Lines: the paper's tail form
    exp(-(u/s)^β) (section 5.2: β ≈ 1 at p_M = 1, β > 1 below), fitted by maximum likelihood to the
    counts above u = 1.5 (:func:`grainstress.observables.tail.fit_tail_counts`).  The fit's Fisher
    error assumes independent sites, which a silo's are not, so β is given without one.
    """
    full = {"silo.width": 1000, "ensemble.realisations": 256}
    fig, ax = axes()
    a = ax[0, 0]
    data = {}
    deep = 1024 if size == "full" else 512
    # at least 4 granules of 32 realisations at CI size: the error bars come from their spread
    ci = {} if size == "full" else {"ensemble.realisations": 128}
    for name, H in (("three-leg-pM1", 256), ("three-leg-pM1", deep), ("three-leg-pM05", 256)):
        s = scene(name, size, full, **{"silo.height": H, "observe.depths": [H], **ci})
        W, p_max, R = s.silo.width, s.model.p.p_max, s.ensemble.realisations
        key = f"pM{p_max:g}_H{H}"
        data.update(_histo3leg_curve(a, run(s).dataset.sel(hist_depth=H), key, f"p_M = {p_max:g}, depth {H}"))
    a.set_yscale("log")
    a.set_ylim(1e-5 if size == "full" else 1e-4, 3.0)
    a.set_xlim(0.0, 6.0)
    a.set_xlabel(r"$u = \sigma_{zz}/\langle\sigma_{zz}\rangle$")
    a.set_ylabel("P(u), negative forces removed")
    a.legend(fontsize=8, frameon=False, title=f"width {W}, {R} realisations; lines: fits of " + r"$e^{-(u/s)^\beta}$",
             title_fontsize=8)
    path = save(fig, out / "histo3leg.png")
    b = [float(data[f"beta_pM{pm}_H{h}"]) for pm, h in (("1", 256), ("1", deep), ("0.5", 256))]
    return Figure("histo3leg", path, f"Three-leg model, periodic silos of width {W}, {R} realisations: histograms "
                  "of the vertical force with negative values removed, error bars from the spread between "
                  "realisations. Lines: the tail form exp(-(u/s)^β) of section 5.2, fitted above u = 1.5 (β without "
                  f"an error bar: the sites of a silo are correlated). p_M = 1 (maximal disorder): a broad tail, "
                  f"β = {b[0]:.2f} at depth 256 and {b[1]:.2f} at depth {deep}; p_M = 0.5: narrower and faster "
                  f"than exponential, β = {b[2]:.2f}. The paper (1000 × 1000 silos) finds β ≈ 1 at p_M = 1 and "
                  "β > 1 below.", data, figure=fig)


def _histo3leg_curve(a, ds, key: str, label: str) -> dict:
    """Points, error bars and the tail fit of one histogram (``ds`` at its depth); the figure's data."""
    from grainstress.observables.tail import fit_tail_counts, tail_log_sf

    n = ds.hist_counts.values.astype(float)
    u = ds.w_bin.values
    du = float(u[1] - u[0])
    total = n.sum() + float(ds.hist_under) + float(ds.hist_over)
    p = n / (n.sum() * du)                          # negatives removed: normalised over 0 <= w < u_max
    err = ds.hist_density_sem.values * total / n.sum()
    keep = n > 0
    bars = a.errorbar(u[keep], p[keep], yerr=err[keep], fmt="o", ms=2.5, lw=0.7)
    edges = np.concatenate([u - du / 2, [u[-1] + du / 2]])
    fit = fit_tail_counts(n, edges, 1.5, over=int(ds.hist_over))
    tail = np.linspace(fit.u_min, edges[-1], 200)
    n_tail = n[edges[:-1] >= fit.u_min - 1e-12].sum() + float(ds.hist_over)
    pfit = n_tail / n.sum() * np.exp(-(tail / fit.scale) ** fit.beta - tail_log_sf(fit.u_min, fit.beta, fit.scale))
    a.plot(tail, pfit, "-", color=bars[0].get_color(), lw=1.1, label=f"{label}: β = {fit.beta:.2f}")
    return {f"u_{key}": u, f"P_{key}": p, f"P_sem_{key}": err, f"negative_{key}": np.array(float(ds.hist_negative_fraction)),
            f"beta_{key}": np.array(fit.beta), f"fit_scale_{key}": np.array(fit.scale), f"fit_u_{key}": tail,
            f"fit_P_{key}": pfit}
