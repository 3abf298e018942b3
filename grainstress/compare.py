"""Simulation against theory wherever the scene matches a known result, each with a pass/fail verdict.

:func:`comparisons` collects every model's closed forms through its registry entry's ``compare``
(``grainstress/models/<model>/compare.py``), so nothing here branches on the model; each is a
:class:`~grainstress.comparison.Comparison` with the verdict described there (Bonferroni at
α = 1e-3 over its points, errors from the spread between realisations, stated allowances).
``grainstress compare --check`` fails on any fail, or when nothing could be checked
(:func:`check`); :func:`plot_comparisons` draws them.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from grainstress.comparison import (ALPHA, MIN_DOF, Comparison, Verdict, conservation_profile,  # noqa: F401
                                    moments_dof, reference_state, rounding_allowance, threshold)


def comparisons(res) -> list[Comparison]:
    """Every comparison with theory that applies to ``res``: the model-independent ones here, then
    the model's own (its registry entry's ``compare``)."""
    from grainstress.models import registry

    plan = res.plan
    out = registry.comparisons(res.scene.model.kind, res)   # the model's own closed forms
    for c in out:
        c.rounding = max(c.rounding, rounding_allowance(plan))
        if not plan.uses_rng:       # no disorder: every realisation is the mean, exactly
            c.err = np.where(np.isfinite(c.err), c.err, 0.0)
            c.dof = None
    return out


TOLERANCE = (f"verdict: every point within z·err + allowance + rounding, z the Bonferroni quantile at "
             f"alpha = {ALPHA:g} per comparison over its points (Student t with the error's dof); "
             f"errors from the spread between realisations")


def tally(comps: list[Comparison]) -> str:
    """One line: how many comparisons passed, failed and were not checked."""
    words = [c.verdict().word for c in comps]
    return (f"{words.count('PASS')} passed, {words.count('FAIL')} failed, {words.count('n/a')} not checked "
            f"(of {len(words)})")


def check(comps: list[Comparison]) -> bool:
    """True when no comparison fails and at least one was checked."""
    vs = [c.verdict() for c in comps]
    return any(v.passed is True for v in vs) and not any(v.passed is False for v in vs)


def plot_comparisons(comps: list[Comparison], path: str | Path, title: str = "") -> Path:
    """One panel per comparison (simulation with error bars and theory, pulls below) in a PNG.

    Uses matplotlib's object interface (no pyplot): no backend is selected or changed.
    """
    from matplotlib.figure import Figure

    n = len(comps)
    cols = min(3, max(1, n))
    rows = -(-n // cols)
    fig = Figure(figsize=(4.6 * cols, 4.8 * rows), dpi=110)
    axes = fig.subplots(2 * rows, cols, squeeze=False, gridspec_kw={"height_ratios": [3, 1] * rows})
    for i, c in enumerate(comps):
        ax, rx = axes[2 * (i // cols), i % cols], axes[2 * (i // cols) + 1, i % cols]
        v = c.verdict()
        used = c.points()
        ax.errorbar(c.x[used], c.sim[used], yerr=c.err[used], fmt="o", ms=2, lw=0.6, label="simulation")
        if (~used).any():
            ax.plot(c.x[~used], c.sim[~used], "o", ms=2, color="0.7", label="not in the verdict")
        order = np.argsort(c.x)
        ax.plot(c.x[order], c.theory[order], "k-", lw=0.9, label="theory")
        tol = c.tolerance()[order]
        if np.any(np.asarray(c.allow) > 0) and np.isfinite(tol).all():
            ax.fill_between(c.x[order], c.theory[order] - tol, c.theory[order] + tol, color="0.85", lw=0,
                            label="allowance")
        if c.name.startswith("P(u)"):
            ax.set_yscale("log")
            ax.set_ylim(max(float(np.min(c.sim[c.sim > 0], initial=1.0)) / 3, 1e-8), None)
        ax.set_title(f"{v.word}: {c.name}", fontsize=8, color={"PASS": "k", "FAIL": "r"}.get(v.word, "0.4"))
        ax.legend(fontsize=6, title=c.label, title_fontsize=5)
        ax.tick_params(labelsize=6)
        rx.plot(c.x[used], c.pulls[used], ".", ms=2)
        rx.plot(c.x[~used], c.pulls[~used], ".", ms=2, color="0.7")
        rx.axhline(0, color="k", lw=0.5)
        if np.isfinite(v.z):
            for s in (-1, 1):
                rx.axhline(s * v.z, color="r", lw=0.5, ls=":")
        rx.set_ylabel("pull (σ)", fontsize=7)
        rx.set_xlabel(c.xlabel, fontsize=7)
        rx.tick_params(labelsize=6)
    for j in range(n, rows * cols):
        axes[2 * (j // cols), j % cols].axis("off")
        axes[2 * (j // cols) + 1, j % cols].axis("off")
    if title:
        fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path)
    return path
