"""What a report figure returns, and the shared plotting set-up."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np


@dataclass
class Figure:
    name: str                      # the paper's figure label
    path: Path
    caption: str
    data: dict[str, np.ndarray] = field(default_factory=dict)
    simulated: bool = True         # False: theory only (the model is not simulated yet)


def axes(ncols=1, nrows=1, **kw):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(nrows, ncols, figsize=(5.2 * ncols, 3.9 * nrows), dpi=110, squeeze=False, **kw)
    return plt, fig, ax


def save(plt, fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
