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
    """Every comparison with theory that applies to ``res``: the model-independent ones here, then
    the model's own (its registry entry's ``compare``)."""
    from grainstress.models import registry

    ds, scene, plan = res.dataset, res.scene, res.plan
    out: list[Comparison] = []
    if "profile_mean" in ds and plan.periodic:     # every model: the vertical force is conserved
        d = ds.depth.values
        out.append(Comparison("profile <w>(d)", "weight conservation: d w_g + mean overload", d, "depth",
                              ds.profile_mean.values, ds.profile_sem.values / np.sqrt(plan.width),
                              np.asarray(plan.nominal_means), exact=True))
    out += registry.comparisons(scene.model.kind, res)   # the model's own closed forms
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
