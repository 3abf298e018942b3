"""Figure ``restarts`` (not a figure of the paper: its claim of section ``numerics``, issue 17 part 1): does
the characteristics network's force histogram become stationary when the network is restarted every t_D?

The paper: restarting on a regular lattice every t_D, "where the forces are obtained by averaging over
the nearest neighbours belonging to the 'old' lattice", the histograms "reach a stationary limit".  Left:
var(u), u = F_t/<F_t>, averaged over each restart cycle, against depth, for every reading of the restart
(scene keys ``model.restart`` / ``restart_shear``; scene.py of the model), at the paper's t_D = 10a and
Δ = 0.1 (c0 = 1); error bars: the spread between granules of 32 realisations.  Right: P(u) over the
deepest cycle on a log scale, u relative to the measured mean (for the non-conservative ``nearest`` it
falls below d·w_g), the fraction of negative F_t in the legend; the drift exponent α between the last two
cycles' var(u) with its jackknife error (:mod:`grainstress.observables.stationarity`; the tail exponent β
is in the table of ``python -m benchmarks.characteristics --table``, benchmarks/RESULTS.md).
Sizes: CI 32 columns × 400a, 128 realisations per reading; full 256 × 1600a, 512; the built-in scene's
``run.backend = "auto"``: NumPy on a CPU, Warp on CUDA where a GPU is present (one batch a reading).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from grainstress.report.figure import Figure, axes, save, scene

READINGS = (("cic", {}), ("cic/reset", {"model.restart_shear": "reset"}),
            ("cic_staggered", {"model.restart": "cic_staggered"}),
            ("cic_staggered/reset", {"model.restart": "cic_staggered", "model.restart_shear": "reset"}),
            ("nearest", {"model.restart": "nearest"}),
            ("nearest_conservative", {"model.restart": "nearest_conservative"}))
T_D, DELTA = 10.0, 0.1


def _run(s):
    """Granule summaries of a run of ``s`` on its kernel (NumPy or Warp as ``auto`` picks)."""
    from grainstress.models.registry import make_kernel, plan_from_scene
    from grainstress.observables.stationarity import Granules

    plan = plan_from_scene(s)
    k = make_kernel(s, plan)
    granules = []
    R = s.ensemble.realisations
    with np.errstate(all="ignore"):
        for r0 in range(0, R, 512):
            granules += k.run_batch(r0, min(R, r0 + 512)).granules
    return plan, Granules.from_batches(granules, sorted(set(plan.hist_depths)))


def restarts(size: str, out: Path) -> Figure:
    from grainstress.observables.stationarity import restart_statistics, window_generations

    W, T, R = (256, 1600.0, 512) if size == "full" else (32, 400.0, 128)
    H = int(2 * T)
    n_d = int(2 * T_D)
    last = window_generations(H, n_d)
    observed = window_generations(H // 2, n_d) + last
    fig, ax = axes(2)
    a, b = ax[0, 0], ax[0, 1]
    data = {}
    for name, keys in READINGS:
        s = scene("characteristics", size, None, **{"silo.width": W, "silo.height": H, "ensemble.realisations": R,
                                                    "model.delta": DELTA, "model.restart_depth": T_D,
                                                    "observe.depths": observed, "observe.profile": True,
                                                    "observe.histogram": {"bins": 120, "u_max": 6.0}, **keys})
        plan, gr = _run(s)
        G = gr.n.shape[0]
        # var(u) per cycle and granule (each granule's own moments), then mean and spread over granules
        with np.errstate(all="ignore"):
            per = gr.m2 / gr.n / (gr.s1 / gr.n) ** 2                   # (G, H)
        cycles = np.arange(n_d, H + 1, n_d)
        cyc = np.stack([per[:, c - n_d:c].mean(axis=1) for c in cycles], axis=1)   # (G, cycles)
        v, e = cyc.mean(axis=0), cyc.std(axis=0, ddof=1) / np.sqrt(G)
        t = cycles * plan.tau0
        line = a.errorbar(t, v, yerr=e, fmt="o-", ms=2.5, lw=0.9, label=name)
        st = restart_statistics(gr, n_d=n_d, windows=[H // 2, H], generation_depth=plan.tau0,
                                nominal_means=plan.nominal_means, edges=np.linspace(0, 6.0, 121), u_mins=(),
                                groups=G)
        c = gr.counts[:, [gr.hist_depths.index(d) for d in last]].sum(axis=(0, 1)).astype(float)
        total = c.sum()
        mean, _ = gr.pooled(np.arange(G))
        ratio = float(np.mean(mean[np.asarray(last) - 1] / np.asarray(plan.nominal_means)[np.asarray(last) - 1]))
        u = (0.025 + 0.05 * np.arange(120)) / ratio                    # relative to the measured mean
        p = c[1:-1] / (total * 0.05 / ratio)
        keep = p > 0
        b.plot(u[keep], p[keep], "o", ms=2.5, color=line[0].get_color(),
               label=f"{name}: negative {c[0] / total:.3f}")
        key = name.replace("/", "_")
        data.update({f"t_{key}": t, f"var_u_{key}": v, f"var_u_sem_{key}": e, f"u_{key}": u, f"P_{key}": p,
                     f"negative_{key}": np.array(c[0] / total), f"alpha_{key}": np.array(st["alpha"]),
                     f"mean_ratio_{key}": np.array(ratio)})
    a.set_yscale("log")
    a.set_xlabel("depth t (a)")
    a.set_ylabel("var(u) per restart cycle, u = F_t/<F_t>")
    a.legend(fontsize=7, frameon=False, title=f"t_D = {T_D:g}a, Δ = {DELTA:g}; width {W}, {R} realisations",
             title_fontsize=7)
    b.set_yscale("log")
    b.set_ylim(1e-5 if size == "full" else 1e-4, 30.0)
    b.set_xlim(-0.1, 6.0)
    b.set_xlabel(f"u = F_t/<F_t> over the last cycle (t = {T - T_D:g}-{T:g}a)")
    b.set_ylabel("P(u)")
    b.legend(fontsize=7, frameon=False)
    path = save(fig, out / "restarts.png")
    alphas = {n: data[f"alpha_{n.replace('/', '_')}"] for n, _ in READINGS}
    settled = [n for n, (x, e) in alphas.items() if abs(x) <= 3 * e]
    drift = "; ".join(f"{n} α = {x:.2f} ± {e:.2f}" for n, (x, e) in alphas.items())
    return Figure("restarts", path, "Characteristics network (section numerics) restarted every t_D = 10a at "
                  "Δ = 0.1, under each reading of the restart (scene keys model.restart, restart_shear): left, "
                  "var(u) of each restart cycle against depth (error bars: spread between granules of 32 "
                  "realisations); right, P(u) over the deepest cycle. The paper says the histograms reach a "
                  "stationary limit. Drift exponent α = d ln var(u)/d ln t between the cycles ending at "
                  f"{T / 2:g}a and {T:g}a (jackknife errors over granules): {drift}; within 3 errors of 0: "
                  f"{', '.join(settled) or 'none'} (what each reading gives and why: grainstress/theory/NOTES.md).",
                  data, figure=fig)
