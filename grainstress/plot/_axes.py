"""Shared set-up of the figures: where the axes come from, the results they show, the title.

No function here (or anywhere in :mod:`grainstress.plot`) selects a matplotlib backend: a new
figure comes from ``pyplot.subplots`` (so a notebook shows it inline), or the caller passes its
own axes, and files are written by :func:`grainstress.plot.save` from a bare
:class:`matplotlib.figure.Figure`, which needs no backend at all.
"""
from __future__ import annotations

import textwrap
from pathlib import Path

FIGSIZE = (6.0, 4.2)       # inches: one panel, readable at 100 % with the default 10 pt fonts
LEGEND = {"fontsize": 8, "frameon": False}


def results_of(results):
    """A :class:`~grainstress.results.Results` from itself or from the path of a results file."""
    if isinstance(results, (str, Path)):
        from grainstress.runners.ensemble import open_results

        return open_results(results)
    return results


def axes_for(ax):
    """``ax`` itself, or the axes of a new one-panel pyplot figure."""
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    _, ax = plt.subplots(figsize=FIGSIZE, layout="constrained")
    return ax


def title(ax, res, what: str) -> None:
    """``what`` of the scene, its realisations and the model line of its plan."""
    model = textwrap.shorten(res.plan.effects()[0], width=56, placeholder=" ...")
    ax.set_title(f"{res.scene.name}: {what}\n{res.completed} realisations, {model}", fontsize=9)


def need(ds, var: str, what: str, key: str) -> None:
    """Refuse a results file without ``var``: one line naming the scene key that observes it."""
    if var not in ds:
        raise ValueError(f"the results hold no {what}: set {key} in the scene and run it again")
