"""The 2+1-D q-model's theory curves for the figures of :mod:`grainstress.plot` (its registry ``curves``).

* ``histogram``: uniform q on N legs, the Gamma law of parameter N (eq. ``exptail``): the deep-silo
  law, which P(u) approaches as var(u) = 1/N - (a + b ln d)/d (:mod:`grainstress.theory.layers`,
  ``grainstress/theory/NOTES.md``).
"""
from __future__ import annotations

import numpy as np

from grainstress.theory.curve import Curve


def curves(res, what: str) -> list[Curve]:
    """The 2+1-D q-model curves of observable ``what`` for ``res`` (the histogram's only)."""
    plan = res.plan
    if what != "histogram" or plan.family.name != "uniform" or not plan.hist_depths:
        return []
    from grainstress.theory import pstar_pdf

    u = np.linspace(0.0, plan.hist_umax, 401)[1:]
    return [Curve(f"Gamma law, N = {plan.legs} (eq. exptail, deep silo)", u, pstar_pdf(u, plan.legs))]
