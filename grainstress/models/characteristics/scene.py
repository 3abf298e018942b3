"""Scene section of the characteristics network (section ``numerics``, figures ``reseau``, ``carac``, ``green``).

The random symmetric model (eqs. ``CRR``, ``RW``) solved on the network of
its own characteristics: every point ("grain") carries a speed
c0(x,t) = c0·tan(π/4 + θ), θ uniform in ±Δπ/4, and each generation is born
at the crossings of its parents' characteristics (kernel formulae in
:mod:`grainstress.models.characteristics.formulae`).

Units.  x in lattice spacings a (the spacing of the regular top row);
``silo.height`` counts *generations* (rows): depth d is generation n = d - 1.
Without disorder a generation advances by τ0 = a/(2c0) in depth, so the
nominal depth of generation n is n·a/(2c0) (the measured one is the
``gen_depth`` observable).  ``restart_depth`` is t_D in units of a: the
network is re-laid on the regular lattice every n_D = round(2c0·t_D/a)
generations (n_D = 20 for the paper's t_D = 10a at c0 = 1).

Keys::

    [model]
    kind = "characteristics"
    c0 = 1.0              # bare speed of light, > 0
    delta = 0.1           # Δ in [0, 1): θ uniform in ±Δπ/4
    restart_depth = 10.0  # t_D (optional; absent: never restart)
"""
from __future__ import annotations

import math
from typing import Literal, Optional

from pydantic import Field

from grainstress.models.section import Section


class Characteristics(Section):
    """The characteristics-network scheme of section ``numerics`` (random symmetric model, eq. ``RW``)."""

    kind: Literal["characteristics"] = "characteristics"
    c0: float = Field(default=1.0, gt=0.0, le=1e3, description="bare speed of light c0 = tan φ")
    delta: float = Field(ge=0.0, lt=1.0, description="Δ: θ uniform in [-Δπ/4, Δπ/4]")
    restart_depth: Optional[float] = Field(default=None, gt=0.0, le=1e9,
                                           description="t_D in lattice spacings a; absent: never restart")

    @property
    def tau0(self) -> float:
        """Depth advanced by one generation without disorder: a/(2c0)."""
        return 0.5 / self.c0

    @property
    def restart_generations(self) -> int:
        """n_D = round(t_D/τ0) = round(2c0·t_D) generations between restarts (0: never)."""
        if self.restart_depth is None:
            return 0
        return int(math.floor(self.restart_depth / self.tau0 + 0.5))


def characteristics_checks(s):
    """Cross checks of the characteristics network: geometry (a sandpile within the network's cone: a
    generation spreads by a/2 over a depth tau0 = a/(2 c0)), restart period, observables it has."""
    from grainstress.models.geometry import pile_checks, rng_refused, walls_refused

    m = s.model
    yield from rng_refused(s)
    yield from walls_refused(s, m.kind)
    if s.silo.boundary != "periodic":
        yield (f"silo.boundary: must be 'periodic' for model.kind = 'characteristics' (the network of "
               f"figure carac wraps around), got {s.silo.boundary!r}")
    if m.restart_depth is not None and m.restart_generations < 1:
        yield (f"model.restart_depth: must be >= a/(4 c0) = {0.25 / m.c0:.6g} so that a restart comes after "
               f"at least one generation (one generation is a/(2 c0) = {m.tau0:.6g} deep), got {m.restart_depth!r}")
    obs = s.observe
    if obs.correlation is not None:
        yield "observe.correlation: is not measured by model.kind = 'characteristics', got a [observe.correlation] table"
    if obs.outflow:
        yield "observe.outflow: is not measured by model.kind = 'characteristics' (periodic only), got true"
    if obs.fields:
        yield "observe.fields: is not stored by model.kind = 'characteristics', got true"
    yield from pile_checks(s, a=m.tau0, cone=m.c0,
                           why=f"the network's cone, c = 1/tan(phi) >= c0 = {m.c0:g}, the undisordered "
                               "characteristics' speed")
