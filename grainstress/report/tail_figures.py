"""Figure ``tail`` (not a figure of the paper: its claim of section 2.1, issue 17 part 3): how far out in the
tail of P(w) the exponent β of bounded q shows.

The paper: with every q <= q_M < 1, the fixed point of eq. ``recu`` decays faster than an exponential,
ln P*(w) ~ -w^β with β = ln N / ln(N q_M) (the unlabelled equation after eq. ``exptail``; 1.47 for N = 2,
q_M = 0.8), a statement about w -> ∞.  What a histogram can show is the local exponent
β_loc(u) = d ln(-ln S)/d ln u of the survival function S(u) = P(U > u), u = w/<w>_d, which tends to β
only as 1/ln S (:mod:`grainstress.observables.tail_slope`).  Each panel (one case: N legs, q_max) plots
β_loc against u on windows of 0.1 in ln u: the simulated q-model at the deepest and shallowest of the
depths d/4, d/2, d (the distribution still narrows with depth, a bias ∝ 1/√d), its extrapolation
β_∞ through β_loc(d) = β_∞ + b/√d, the mean-field fixed point of eq. ``recu`` for the same q law
(deterministic; marked where S = 1e-3 ... 1e-30) and β.  Windows shown: at least 100 pooled sites beyond
them at every depth.  Error bars: the delete-one jackknife over 16 independent groups of realisations
(the extrapolation refitted in each).  Simulation and analysis: :mod:`grainstress.far_tail`.

Sizes: CI, N = 2, q_max = 0.8 on a periodic silo of 64 columns and 256 rows, 2^21 sites at each depth
(~10 s on 2 CPU cores); full, the four cases N = 2, 3 × q_max = 0.8, 0.7 at the GPU size (1.02e10 sites
at depth 256 for N = 2, 128 for N = 3) when CUDA is present, else at the CPU size (2^24 sites).
Units: u, S and β dimensionless; depths in rows.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from grainstress.report.figure import Figure, axes, save

S_MARKS = (1e-3, 1e-6, 1e-9, 1e-15, 1e-30)      # S levels marked on the mean-field curve


def tag(N: int, q_max: float) -> str:
    """The suffix of a case's keys in the figure's data, e.g. ``N2_q0.8``."""
    return f"N{N}_q{q_max:g}"


def _panel(ax, c: dict, data: dict) -> None:
    from grainstress.far_tail import U_LO

    a, mf = c["analysis"], c["mean_field"]
    key = tag(c["N"], c["q_max"])
    win = np.asarray(a["windows"])
    um = np.sqrt(win[:, 0] * win[:, 1])
    depths = list(c["depths"])
    D = [a["depth"][str(d)] for d in depths]
    get = lambda k: np.stack([np.asarray(x[k], dtype=float) for x in D])      # noqa: E731
    beta, err, sites, S_hi = get("beta_S"), get("err_S"), get("tail_sites"), get("S_hi")
    usable = np.stack([np.asarray(x["usable"], dtype=bool) for x in D])
    ok = np.asarray(a["inf_usable"], dtype=bool)
    for j, style in ((0, dict(ms=3, mfc="none", alpha=0.5)), (len(depths) - 1, dict(ms=4))):
        ax.errorbar(um[ok], beta[j][ok], err[j][ok], fmt="o", color="C0", capsize=2, lw=1,
                    label=f"simulation, d = {depths[j]}", **style)
    inf, inf_err = np.asarray(a["inf_S"], dtype=float), np.asarray(a["inf_err_S"], dtype=float)
    ax.errorbar(um[ok] * 1.01, inf[ok], inf_err[ok], fmt="s", color="C2", ms=4, capsize=2, lw=1,
                label=r"simulation, $d\to\infty$ (β_∞ + b/√d)")
    # the curve at every 4th node (du = 1/64, the histogram's bin width), as the benchmark stores it: on the
    # grid's own du = 1/256 its central differences carry rounding steps of ~1e-5 for u > 7
    u, S, b = (np.asarray(mf[k], dtype=float)[::4] for k in ("u", "S", "beta_loc"))
    keep = (u >= U_LO) & (S > 1e-40)
    ax.plot(u[keep], b[keep], "k-", lw=1.2, label="mean-field fixed point (eq. recu)")
    for target in S_MARKS:
        i = int(np.argmax(S < target))
        if S[i] < target and keep[i]:
            ax.plot(u[i], b[i], "k|", ms=8)
            ax.annotate(f"$S=10^{{{int(round(np.log10(target)))}}}$", (u[i], b[i]), fontsize=7, xytext=(2, 5),
                        textcoords="offset points")
    ax.axhline(a["beta"], color="C3", ls=":", lw=1.2, label=f"β = ln N/ln(N q_max) = {a['beta']:.3f}")
    ax.set_xscale("log")
    import matplotlib.ticker as mt

    ax.xaxis.set_major_locator(mt.FixedLocator([1.25, 1.5, 2, 3, 4, 6, 8, 10, 16]))
    ax.xaxis.set_major_formatter(mt.FormatStrFormatter("%g"))
    ax.xaxis.set_minor_locator(mt.NullLocator())
    ax.set_title(f"N = {c['N']}, q_max = {c['q_max']:g}: {c['sites_per_depth']:.2g} sites at each depth, "
                 f"width {c['width']}", fontsize=9)
    ax.set_xlabel("u = w/<w>_d")
    ax.set_ylabel("β_loc(u) = d ln(-ln S)/d ln u")
    ax.legend(fontsize=7, frameon=False, loc="upper right")
    data.update({
        f"windows_{key}": win, f"u_{key}": um, f"depths_{key}": np.asarray(depths),
        f"beta_loc_{key}": beta, f"beta_loc_err_{key}": err, f"tail_sites_{key}": sites, f"S_hi_{key}": S_hi,
        f"usable_{key}": usable, f"beta_inf_{key}": inf, f"beta_inf_err_{key}": inf_err,
        f"beta_inf2_{key}": np.asarray(a["inf2_S"], dtype=float),
        f"beta_inf2_err_{key}": np.asarray(a["inf2_err_S"], dtype=float), f"inf_usable_{key}": ok,
        f"mf_window_{key}": np.asarray(a["mf_S"], dtype=float), f"mf_u_{key}": u, f"mf_S_{key}": S,
        f"mf_beta_loc_{key}": b, f"beta_{key}": np.array(a["beta"]), f"groups_{key}": np.array(c["groups"]),
        f"sites_{key}": np.array(c["sites_per_depth"])})


def tail(size: str, out: Path) -> Figure:
    from grainstress.backends.select import cuda_present
    from grainstress.far_tail import SIZES, measure

    sim = "ci" if size != "full" else ("gpu" if cuda_present() else "cpu")
    cases = SIZES[sim]["cases"]
    Ns = sorted({N for N, _ in cases})
    qs = sorted({q for _, q in cases}, reverse=True)
    fig, ax = axes(len(qs), len(Ns))
    data: dict[str, np.ndarray] = {}
    runs = []
    for N, q in cases:
        c = measure(N, q, sim)
        _panel(ax[Ns.index(N), qs.index(q)], c, data)
        runs.append(c)
    path = save(fig, out / "tail.png")
    first = runs[0]                                   # N = 2, q_max = 0.8 at every size
    k = tag(first["N"], first["q_max"])
    ok = data[f"inf_usable_{k}"]
    i = int(np.where(ok)[0][-1])                      # the farthest window shown
    mf = first["mean_field"]
    b9 = float(np.interp(9.0, -np.log10(mf["S"]), mf["beta_loc"]))
    lo, hi = data[f"windows_{k}"][i]
    return Figure("tail", path, (
        "The far tail of bounded q (section 2.1): with q <= q_max < 1 the fixed point of eq. recu has "
        "ln P ~ -w^β, β = ln N/ln(N q_max), as w -> ∞. Local exponent β_loc(u) = d ln(-ln S)/d ln u of "
        "S(u) = P(U > u), u = w/<w>_d, on windows of 0.1 in ln u: simulated q-model (periodic silo, bounded "
        f"q; {sim} size; circles: depths {', '.join(map(str, data[f'depths_{k}']))} shown shallowest and "
        "deepest), extrapolated to d -> ∞ by β_loc(d) = β_∞ + b/√d (squares), the mean-field fixed point "
        "of eq. recu for the same q law (line; ticks where S = 1e-3 ... 1e-30) and β (dotted). Error bars: "
        f"delete-one jackknife over {first['groups']} independent groups of realisations. The histogram "
        "narrows with depth and β_∞ meets the mean field; "
        f"N = {first['N']}, q_max = {first['q_max']:g}, on the farthest window shown "
        f"[{lo:.2f}, {hi:.2f}) (S = {data[f'S_hi_{k}'][-1][i]:.1e} beyond it): β_loc(d = "
        f"{data[f'depths_{k}'][-1]}) = {data[f'beta_loc_{k}'][-1][i]:.3f} ± {data[f'beta_loc_err_{k}'][-1][i]:.3f}, "
        f"β_∞ = {data[f'beta_inf_{k}'][i]:.3f} ± {data[f'beta_inf_err_{k}'][i]:.3f}, mean field "
        f"{data[f'mf_window_{k}'][i]:.3f}, β = {data[f'beta_{k}']:.3f}. Even the exact mean field's β_loc is "
        f"{b9:.2f} at S = 1e-9: the paper's β is an asymptote that no histogram of w shows directly "
        "(benchmarks/RESULTS.md §4c)."), data, figure=fig)
