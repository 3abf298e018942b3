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

from grainstress import Scene, run
from grainstress.observables.layout import response_x
from grainstress.report.figure import Figure, axes, save


def green(size: str, out: Path) -> Figure:
    R = 5000 if size == "full" else 1500
    W, H, src = 128, 41, 64
    s = Scene.from_dict({"name": "green", "silo": {"width": W, "height": H},
                         "model": {"kind": "random_symmetric", "c0": 0.6, "sigma": 0.3, "distribution": "uniform",
                                   "tan_psi": 1.0, "corr_rows": 16},
                         "ensemble": {"realisations": R, "seed": 7},
                         "observe": {"profile": False, "response": {"depths": [H], "source": src, "samples": 1}},
                         "run": {"backend": "auto"}})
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
    plt, fig, ax = axes()
    a = ax[0, 0]
    a.plot(x, one, "-", lw=0.6, color="0.55", label="one realisation")
    a.errorbar(x, avg, yerr=sem, fmt="o-", ms=2, lw=0.8, label=f"average of {R}")
    for s_ in (-1, 1):
        a.axvline(s_ * c0t, color="k", lw=0.5, ls="--")
    a.axhline(0, color="k", lw=0.4)
    a.set_xlabel("x (columns)")
    a.set_ylabel(f"R(x, t={H - 1})")
    a.set_xlim(-1.5 * c0t, 1.5 * c0t)
    a.legend(fontsize=7, title="dashed: bare cone ±c0 t", title_fontsize=7)
    path = save(plt, fig, out / "green.png")
    return Figure("green", path, f"Response of the random symmetric model (c0 = 0.6, σ = 0.3 constant over "
                  f"blocks of 16 rows, i.e. ℓ_t = 11.25 in the paper's units), "
                  f"averaged over {R} realisations (points) and for one realisation (grey). Both take negative "
                  "values; the averaged peaks sit inside the bare cone ±c0·t (c_R < c0).",
                  {"x": x, "average": avg, "sem": sem, "single": one, "c0t": np.array(c0t),
                   "cone_speed": np.array(float(ds.cone_speed.sel(depth=H))),
                   "cone_speed_sem": np.array(float(ds.cone_speed_sem.sel(depth=H)))})


def histo3leg(size: str, out: Path) -> Figure:
    W = 1000 if size == "full" else 256
    R = 256 if size == "full" else 32
    plt, fig, ax = axes()
    a = ax[0, 0]
    data = {}
    for p_max, H, style in ((1.0, 256, "-"), (1.0, 1024 if size == "full" else 512, "--"), (0.5, 256, ":")):
        s = Scene.from_dict({"name": "histo3leg", "silo": {"width": W, "height": H},
                             "model": {"kind": "three_leg", "tan_psi": 1.0, "p": {"kind": "uniform", "p_max": p_max}},
                             "ensemble": {"realisations": R, "seed": 1},
                             "observe": {"depths": [H], "histogram": {"bins": 60, "u_max": 6.0}, "profile": False},
                             "run": {"backend": "auto"}})
        ds = run(s).dataset.sel(hist_depth=H)
        n = ds.hist_counts.values.astype(float)
        u = ds.w_bin.values
        p = n / (n.sum() * (u[1] - u[0]))          # negatives removed: normalised over w >= 0
        keep = n > 0
        key = f"pM{p_max:g}_H{H}"
        a.semilogy(u[keep], p[keep], style, lw=1.2 if p_max == 1 else 0.8, label=f"p_M = {p_max:g}, height {H}")
        data[f"u_{key}"], data[f"P_{key}"] = u, p
        data[f"negative_{key}"] = np.array(float(ds.hist_negative_fraction))
    a.set_xlabel(r"$w/\langle w\rangle$")
    a.set_ylabel("P (negative forces removed)")
    a.legend(fontsize=7)
    path = save(plt, fig, out / "histo3leg.png")
    return Figure("histo3leg", path, f"Three-leg model, periodic silos of width {W}: histograms of the vertical "
                  "force with negative values removed. p_M = 1 (maximal disorder): exponential-like tail, broad; "
                  "p_M = 0.5: narrower, faster than exponential (stretched exponential with β > 1).", data)
