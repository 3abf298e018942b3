"""Theory curves drawn beside a simulated observable.

The model-independent ones live here (the mean profile of a periodic silo, fixed by the
conservation of the vertical force); a model's own closed forms come from its registry entry's
``curves`` (:func:`grainstress.models.registry.theory_curves`), so that no plot branches on the
model's kind.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

WHATS = ("histogram", "response", "profile", "pressure", "correlation")
"""The observables a figure can show (``grainstress plot --what``)."""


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


def theory_curves(res, what: str) -> list[Curve]:
    """Every theory curve that applies to observable ``what`` of the results ``res``."""
    from grainstress.models import registry

    if what not in WHATS:
        raise ValueError(f"what: must be one of {', '.join(WHATS)}, got {what!r}")
    out: list[Curve] = []
    plan = res.plan
    if what == "profile" and plan.periodic:
        d = np.arange(1, plan.height + 1)
        out.append(Curve("d·w_g + mean overload (conservation, periodic sides)", d,
                         np.asarray(plan.nominal_means, dtype=float)))
    return out + registry.theory_curves(res.scene.model.kind, res, what)
