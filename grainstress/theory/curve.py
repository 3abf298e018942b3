"""A theory curve to draw beside a simulated observable: what the models' ``curves`` return.

It lives with the theory, below the models and the figures, so that a model can build one without
importing :mod:`grainstress.plot` (which imports the models' registry).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Curve:
    """One theory curve: ``y`` at ``x`` in the units of the plotted observable.

    ``label`` names the theory (equation label and conditions); ``depth`` is the depth it belongs
    to, or ``None`` when one curve holds at every depth (a stationary law).
    """

    label: str
    x: np.ndarray
    y: np.ndarray
    depth: int | None = None
