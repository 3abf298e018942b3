"""Scene checks of the geometry that several models share: the sandpile inside the silo and within
its lattice cone (eq. ``eps``), the silo walls, and the mean overload per column."""
from __future__ import annotations

import math


def mean_overload(s) -> float:
    """The overload's mean per top grain (a point load spread over the width)."""
    ov = s.load.overload
    return {"none": 0.0, "uniform": getattr(ov, "B0", 0.0), "random": getattr(ov, "mean", 0.0),
            "point": getattr(ov, "magnitude", 0.0) / s.silo.width}[ov.kind]


def walls_refused(s, kind: str):
    """The walls (section 2.5) are a q-model effect: other models refuse them, naming the key."""
    if s.silo.boundary in ("reflecting", "absorbing"):
        yield (f"silo.boundary: {s.silo.boundary!r} walls are implemented for model.kind = 'q' only; "
               "use 'periodic' or 'open'")


def rng_refused(s):
    """Philox4x32-7 is offered for the q-model only so far."""
    if s.run.rng != "philox4x32-10":
        yield (f"run.rng: {s.run.rng!r} is offered for model.kind = 'q' only so far; "
               f"use 'philox4x32-10' for model.kind = {s.model.kind!r}")


def pile_checks(s, a: float, cone: float = 1.0,
                why: str = "the lattice cone, c = 1/tan(phi) >= 1 lattice unit per row"):
    """A sandpile (``[pile]``) inside the silo and no steeper than the model's cone.

    ``a``: columns per unit of c per row (the lattice unit; the characteristics network: a/(2c0) per
    generation); ``cone``: the least edge speed c, in the units of c, and ``why`` what it is.
    """
    p = s.pile
    if p is None:
        return
    c = 1.0 / math.tan(math.radians(p.slope_deg))
    if c < cone:
        yield (f"pile.slope_deg: must be <= {math.degrees(math.atan(1.0 / cone)):.6g} ({why}), "
               f"got {p.slope_deg!r} (c = {c:.4g})")
    if s.silo.boundary != "periodic":
        yield f"silo.boundary: a pile sits in an unbounded periodic box; use 'periodic', got {s.silo.boundary!r}"
    centre = s.silo.width // 2 if p.center is None else p.center
    half = c * (s.silo.height - 1 + p.cap) * a
    if centre - half < 0 or centre + half > s.silo.width - 1:
        yield (f"silo.width: the pile's base spans columns {centre - half:.1f}..{centre + half:.1f}; the silo "
               f"must contain it (width >= {math.ceil(2 * half) + 2} centred), got width {s.silo.width}")
