"""Theory curves drawn beside a simulated observable.

The model-independent ones live here (the mean profile of a periodic silo, fixed by the
conservation of the vertical force); a model's own closed forms come from its registry entry's
``curves`` (:func:`grainstress.models.registry.theory_curves`), so that no plot branches on the
model's kind.
"""
from __future__ import annotations

import numpy as np

from grainstress.theory.curve import Curve

WHATS = ("histogram", "response", "profile", "pressure", "correlation")
"""The observables a figure can show (``grainstress plot --what``)."""

__all__ = ["Curve", "WHATS", "theory_curves"]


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
