"""What a report figure returns, and the shared plotting set-up."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np


@dataclass
class Figure:
    name: str                      # the paper's figure label
    path: Path
    caption: str
    data: dict[str, np.ndarray] = field(default_factory=dict)
    simulated: bool = True         # False: theory only (the model is not simulated yet)
    figure: Any = None             # the matplotlib Figure drawn (tests read its artists), where kept


def axes(ncols=1, nrows=1, **kw):
    """A bare matplotlib Figure and its (nrows, ncols) axes, panels of 5.4 x 4 inches.

    The Figure is not pyplot's: no backend is selected or changed (a notebook that builds the report
    keeps its own), and :func:`save` writes the PNG through the Agg canvas every Figure has.
    """
    from matplotlib.figure import Figure as MplFigure

    fig = MplFigure(figsize=(5.4 * ncols, 4.0 * nrows), dpi=120, layout="constrained")
    return fig, fig.subplots(nrows, ncols, squeeze=False, **kw)


def save(fig, path: Path) -> Path:
    fig.savefig(path)
    return path


def scene(name: str, size: str, full: dict | None = None, **overrides):
    """The built-in scene ``name`` (``grainstress/scene/builtin/NAME.toml``, the CI size of the figure),
    with the dotted-key ``full`` overrides when ``size == "full"`` and then ``overrides``, e.g.
    ``scene("green", size, {"ensemble.realisations": 5000})``."""
    from grainstress.scene import builtin_scene

    changes = {**(full if full and size == "full" else {}), **overrides}
    s = builtin_scene(name)
    return s.replace(**changes) if changes else s
