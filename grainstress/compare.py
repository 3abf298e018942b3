"""Simulation against theory, wherever the scene matches a known result.

Each :class:`Comparison` holds the simulated curve, its standard error and
the theory curve on the same points; residuals are in units of the
statistical error.  Only exact or asymptotically exact results are used:

* ``profile`` (every model): <w>(d) = d·w_g + mean overload (conservation of the vertical force; periodic sides);
* ``response``: the averaged response equals the bare lattice kernel G0
  (eq. ``Q2``, Itô) for any q family with <q_k> = 1/N;
* ``centroid2``: <[x]²>(t) of the exact pair-walk result
  (:mod:`grainstress.theory.lattice_walks`; families with a closed-form E[q_k q_l]);
* ``histogram``: P(u) against the Gamma law of parameter N (eq. ``exptail``,
  uniform q) — asymptotic: the finite-depth bias (~1/√d) shows as residuals.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np


@dataclass
class Comparison:
    name: str
    label: str            # what theory: equation label and conditions
    x: np.ndarray
    xlabel: str
    sim: np.ndarray
    err: np.ndarray
    theory: np.ndarray
    exact: bool           # exact on the lattice (residuals should be O(1)) or asymptotic
    mask: np.ndarray | None = None   # points used in the residual summary (default: all)

    @property
    def pulls(self) -> np.ndarray:
        with np.errstate(invalid="ignore", divide="ignore"):
            p = (self.sim - self.theory) / self.err
        exact_points = self.err == 0
        p[exact_points & np.isclose(self.sim, self.theory, rtol=1e-10, atol=1e-14)] = 0.0
        return p

    def summary(self) -> str:
        p = self.pulls if self.mask is None else self.pulls[self.mask]
        p = p[np.isfinite(p)]
        if p.size == 0:
            return f"{self.name:28s} no points with an error bar"
        kind = "exact" if self.exact else "asymptotic"
        return (f"{self.name:28s} {kind:10s} points {p.size:5d}  max|pull| {np.abs(p).max():7.2f}  "
                f"chi2/dof {np.mean(p ** 2):7.2f}   ({self.label})")


def comparisons(res) -> list[Comparison]:
    from grainstress.formulae.lattice import leg_offset
    from grainstress.observables.layout import response_x
    from grainstress.theory import pstar_pdf
    from grainstress.theory.lattice_walks import centroid_variance, qq_moments

    ds, scene, plan = res.dataset, res.scene, res.plan
    out: list[Comparison] = []
    if "profile_mean" in ds and plan.periodic:     # every model: the vertical force is conserved
        d = ds.depth.values
        out.append(Comparison("profile <w>(d)", "weight conservation: d w_g + mean overload", d, "depth",
                              ds.profile_mean.values, ds.profile_sem.values / np.sqrt(plan.width),
                              np.asarray(plan.nominal_means), exact=True))
    if scene.model.kind != "q":
        return out
    N, fam = plan.legs, scene.model.q.family
    if "response_mean" in ds and plan.periodic:
        for dep in ds.response_depth.values:
            g = np.zeros(plan.width)
            g[plan.response_source] = 1.0
            for t in range(int(dep) - 1):       # fixed-q propagation on the same lattice
                g = sum(np.roll(g / N, leg_offset(k, N, t)) for k in range(N))
            x = response_x(plan, int(dep))
            # far tails where G0 < 1e-4 max G0: a handful of realisations carry them, so their
            # standard error is not Gaussian; compare the body of the kernel
            order = np.argsort(x)
            order = order[g[order] > 1e-4 * g.max()]
            out.append(Comparison(f"response G(x, d={dep})", "eq. Q2: <G> = bare lattice G0 (Ito)", x[order],
                                  "x (columns)", ds.response_mean.sel(response_depth=dep).values[order],
                                  ds.response_sem.sel(response_depth=dep).values[order], g[order], exact=True))
    if "centroid2_mean" in ds and plan.periodic and fam in ("uniform", "binary", "fixed"):
        H = plan.height
        out.append(Comparison("centroid <[x]^2>(d)", "pair-walk exact result; -> t^(1/2) (sec. 2.4)",
                              ds.depth.values, "depth", ds.centroid2_mean.values, ds.centroid2_sem.values,
                              centroid_variance(N, qq_moments(fam, N), H), exact=True))
    if "hist_density" in ds and fam == "uniform":
        u = ds.w_bin.values
        du = float(u[1] - u[0]) if u.size > 1 else 1.0
        for dep in ds.hist_depth.values:
            n = ds.hist_counts.sel(hist_depth=dep).values
            total = n.sum() + float(ds.hist_over.sel(hist_depth=dep) + ds.hist_under.sel(hist_depth=dep))
            out.append(Comparison(f"P(u) at d={dep}", f"eq. exptail: Gamma law of parameter N={N}", u,
                                  "u = w/<w>", n / (total * du), np.sqrt(n) / (total * du),
                                  pstar_pdf(u, N), exact=False))
            out[-1].mask = n >= 10
    return out


def plot_comparisons(comps: list[Comparison], path: str | Path, title: str = "") -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(comps)
    cols = min(3, max(1, n))
    rows = -(-n // cols)
    fig, axes = plt.subplots(2 * rows, cols, figsize=(4.2 * cols, 4.6 * rows), dpi=110, squeeze=False,
                             gridspec_kw={"height_ratios": [3, 1] * rows})
    for i, c in enumerate(comps):
        ax, rx = axes[2 * (i // cols), i % cols], axes[2 * (i // cols) + 1, i % cols]
        ax.errorbar(c.x, c.sim, yerr=c.err, fmt="o", ms=2, lw=0.6, label="simulation")
        ax.plot(c.x, c.theory, "k-", lw=0.9, label="theory")
        if c.name.startswith("P(u)"):
            ax.set_yscale("log")
        ax.set_title(c.name, fontsize=8)
        ax.legend(fontsize=6, title=c.label, title_fontsize=6)
        rx.plot(c.x, c.pulls, ".", ms=2)
        rx.axhline(0, color="k", lw=0.5)
        rx.set_ylabel("pull (σ)", fontsize=7)
        rx.set_xlabel(c.xlabel, fontsize=7)
    for j in range(n, rows * cols):
        axes[2 * (j // cols), j % cols].axis("off")
        axes[2 * (j // cols) + 1, j % cols].axis("off")
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path)
    plt.close(fig)
    return path
