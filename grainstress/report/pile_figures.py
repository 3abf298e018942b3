"""Section 2.5 figure ``pep``: the biased scalar model (Edwards' arches) in a sandpile.

Theory: the D0 = 0 profile (eq. ``eps``) and its smoothing from a numerical
solution of eq. ``epe`` (V0/c = 0.4, two D0 a factor 10 apart), stresses
rescaled by the height t; insets: w(0,t) ∝ 1/V0² and independent of t.
The lattice pile (Edwards' bias V0 sign(x) with noise, N = 2) is overlaid:
its mean profile is the lattice version of eq. ``epe`` with D0 = (1-V0²)/2.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from grainstress import run
from grainstress.theory import pile_profile_eps, solve_epe
from grainstress.theory.pile import epe_center_weight
from grainstress.report.figure import Figure, axes, save, scene


def pep(size: str, out: Path) -> Figure:
    c, V0, t = 1.0, 0.4, 100.0
    fig, ax = axes(3)
    x = np.linspace(-c * t, c * t, 801)
    data = {"x_over_t": x / t, "eps": pile_profile_eps(x, t, V0, c) / t}
    ax[0, 0].plot(x / t, data["eps"], "k-", lw=1.6, label="D0 = 0 (eq. eps)")
    for D0, style in ((1.0, "-"), (0.1, "--")):
        sol = solve_epe(np.array([t]), V0, D0, c=c, n_cells=800)
        ax[0, 0].plot(*_mirrored(sol.x[0] / t, sol.w[0] / t), style, lw=1, label=f"D0 = {D0:g} (eq. epe)")
        data[f"epe_x_{D0:g}"], data[f"epe_w_{D0:g}"] = sol.x[0] / t, sol.w[0] / t
    # the biased lattice pile (Edwards' model, eq. epe on the lattice: D0 = (1 - V0²)/2 a²/row)
    sc = scene("pep", size, {"ensemble.realisations": 1024})      # depth H = t + 1, width 2H + 20
    H, W = sc.silo.height, sc.silo.width
    assert (H, sc.model.bias.V0) == (int(t) + 1, V0)
    ds = run(sc).dataset
    xa = 2.0 * (np.arange(W) + 0.5 * ((H - 1) % 2) - W // 2)          # x in lattice units a
    sim = ds.pressure_mean.sel(pressure_depth=H).values / 2.0          # weight per unit a (rho0 = 1/2)
    keep = sim > 0
    err = ds.pressure_sem.sel(pressure_depth=H).values / 2.0 / (0.5 * t)   # s.e. between realisations
    ax[0, 0].errorbar(xa[keep] / t, sim[keep] / (0.5 * t), yerr=err[keep], fmt="o", ms=2, lw=0.6,
                      label=f"lattice, noise {sc.model.bias.noise:g} ({sc.ensemble.realisations} real.)")
    D0_lat = (1 - V0 ** 2) / 2
    lat = solve_epe(np.array([t]), V0, D0_lat, c=c, rho0=0.5, n_cells=800)
    ax[0, 0].plot(*_mirrored(lat.x[0] / t, lat.w[0] / (0.5 * t)), "k:", lw=1.2,
                  label=f"eq. epe, lattice D0 = {D0_lat:.2f}")
    data.update({"sim_x_over_t": xa[keep] / t, "sim_w_over_t": sim[keep] / (0.5 * t),
                 "epe_lattice_x": lat.x[0] / t, "epe_lattice_w": lat.w[0] / (0.5 * t)})
    ax[0, 0].set_xlabel("x / t")
    ax[0, 0].set_ylabel("w / t")
    ax[0, 0].set_ylim(0.0, 1.5)
    ax[0, 0].set_title(f"profile at depth t = {t:g} (V0/c = {V0 / c:g})", fontsize=10)
    ax[0, 0].legend(fontsize=8, ncol=2, loc="upper center", frameon=False)
    v0s = np.array([0.1, 0.15, 0.2, 0.3, 0.4])
    # t = 400 (not 100): the 1/V0² law needs the pile to be much wider than D0/V0² (finite size)
    w0 = np.array([epe_center_weight(solve_epe(np.array([400.0]), v, 0.5, c=c, n_cells=800))[0] for v in v0s])
    ax[0, 1].loglog(v0s, w0, "o-", ms=4, label="eq. epe, D0 = 0.5, t = 400")
    ax[0, 1].loglog(v0s, w0[0] * (v0s / v0s[0]) ** -2.0, "k--", lw=0.9, label="∝ 1/V0²")
    _plain_log_ticks(ax[0, 1], v0s, [3, 5, 10, 20, 40])
    ax[0, 1].set_xlabel("V0")
    ax[0, 1].set_ylabel("w(0,t)")
    ax[0, 1].set_title("the dip: w(0,t) against V0", fontsize=10)
    ax[0, 1].legend(fontsize=8, frameon=False)
    ts = np.array([25.0, 50.0, 100.0, 200.0, 400.0])
    wt = epe_center_weight(solve_epe(ts, V0, 0.5, c=c, n_cells=800))
    ax[0, 2].plot(ts, wt, "o-", ms=4, label=f"eq. epe, V0 = {V0:g}, D0 = 0.5")
    ax[0, 2].set_ylim(0.0, 1.3 * wt.max())
    ax[0, 2].set_xlabel("t")
    ax[0, 2].set_ylabel("w(0,t)")
    ax[0, 2].set_title("the dip: w(0,t) against depth", fontsize=10)
    ax[0, 2].legend(fontsize=8, frameon=False, loc="lower right")
    data.update({"V0": v0s, "w0_vs_V0": w0, "t": ts, "w0_vs_t": wt})
    path = save(fig, out / "pep.png")
    return Figure("pep", path, "Biased scalar model in a sandpile, V0/c = 0.4: the D0 = 0 profile (eq. eps) and "
                  "its smoothing (eq. epe, D0 = 1 and 0.1). Middle: w(0,t) ∝ 1/V0²; right: w(0,t) is "
                  "independent of t. The local weight has a minimum at x = 0 (the dip). Points: the biased lattice "
                  "sandpile (mean over realisations), against eq. epe at the lattice's D0 (dotted).", data,
                  figure=fig)


def _mirrored(x, w):
    """A half pile (x >= 0) and its mirror image: the profile is even in x."""
    return np.concatenate([-x[::-1], x]), np.concatenate([w[::-1], w])


def _plain_log_ticks(a, xs, ys) -> None:
    """Log axes labelled in plain numbers at ``xs`` and ``ys`` only (no crowded minor labels)."""
    from matplotlib.ticker import FixedLocator, FormatStrFormatter, NullFormatter

    for axis, at in ((a.xaxis, xs), (a.yaxis, ys)):
        axis.set_major_locator(FixedLocator(at))
        axis.set_major_formatter(FormatStrFormatter("%g"))
        axis.set_minor_formatter(NullFormatter())
