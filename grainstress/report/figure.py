"""What a report figure returns, and the shared plotting set-up."""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from grainstress.paper.equations import cite, table

_EQ = re.compile(r"\beqs?\. ")
_LABEL = re.compile(r"[A-Za-z][A-Za-z0-9_']*")


@dataclass
class Figure:
    name: str                      # the paper's figure label
    path: Path
    caption: str
    data: dict[str, np.ndarray] = field(default_factory=dict)
    simulated: bool = True         # False: theory only (the model is not simulated yet)
    figure: Any = None             # the matplotlib Figure drawn (tests read its artists), where kept

    def __post_init__(self):
        self.caption = with_numbers(self.caption)


def with_numbers(text: str) -> str:
    """``eq. Gvw`` -> ``eq. (55) [Gvw]``, ``eqs. coeff1 and ctes2`` -> ``eqs. (49), (52) [coeff1, ctes2]``: the
    published number beside every LaTeX label cited (:mod:`grainstress.paper.equations`); a word after
    "eq." that is not a label is left as it is.

    >>> with_numbers("dashed: eq. Pvs; solid: eq. C2vect on the lattice, eq. 5")
    'dashed: eq. (62) [Pvs]; solid: eq. (65) [C2vect] on the lattice, eq. 5'
    """
    known, out, pos = table(), [], 0
    for m in _EQ.finditer(text):
        labels, end = [], m.end()
        while (lab := _LABEL.match(text, end)) and lab.group(0) in known:
            labels.append(lab.group(0))
            end = lab.end()
            sep = next((s for s in (", ", " and ") if text.startswith(s, end)), None)
            after = _LABEL.match(text, end + len(sep)) if sep else None
            if not (after and after.group(0) in known):
                break
            end += len(sep)
        if labels:
            out += [text[pos:m.start()], cite(*labels)]
            pos = end
    return "".join(out) + text[pos:]


def axes(ncols=1, nrows=1, **kw):
    """A bare matplotlib Figure and its (nrows, ncols) axes, panels of 5.4 x 4 inches.

    The Figure is not pyplot's: no backend is selected or changed (a notebook that builds the report
    keeps its own), and :func:`save` writes the PNG through the Agg canvas every Figure has.
    """
    from matplotlib.figure import Figure as MplFigure

    fig = MplFigure(figsize=(5.4 * ncols, 4.0 * nrows), dpi=120, layout="constrained")
    return fig, fig.subplots(nrows, ncols, squeeze=False, **kw)


def save(fig, path: Path) -> Path:
    """Write ``fig`` to ``path``, every legend, title and label citing the published equation numbers."""
    from matplotlib.text import Text

    for t in fig.findobj(Text):
        t.set_text(with_numbers(t.get_text()))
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
