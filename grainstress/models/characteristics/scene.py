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
    restart = "cic"       # how the forces are re-laid (with restart_depth): "cic" | "cic_staggered" |
                          #   "nearest" | "nearest_conservative"
    restart_shear = "average"   # F_x of the re-laid points: "average" (as F_t) | "reset" (to 0)
    restart_at = "generations"  # "generations" (every n_D) | "depth" (when the mean depth passes k·t_D)

The restart readings (issue 17; "start afresh with a regular lattice, where
the forces are obtained by averaging over the nearest neighbours belonging
to the old lattice", section ``numerics``; the kernels' formulae in
:mod:`grainstress.models.characteristics.formulae`, what each gives in
grainstress/theory/NOTES.md reading 34 and benchmarks/RESULTS.md §4b):

* ``restart``: ``"cic"`` (default) every old point deposits its force on its
  two nearest sites of the generation's own regular lattice with linear
  weights (conservative; the smoothing is as large as the distortion ξ);
  ``"cic_staggered"`` the same deposit on the regular lattice shifted by a/2
  from the previous restart's (the new sites lie between the old ones, so
  each old point gives about half to each of its two nearest new sites
  whatever the distortion: a fixed spread of variance a²/4 per restart,
  conservative);
  ``"nearest"`` the literal reading: each new site takes the plain mean of
  its nearest old point on each side (an old point exactly on the site is
  alone the nearest), not conservative; ``"nearest_conservative"`` every old
  point gives its whole force to its nearest site (conservative, no
  smoothing until |ξ| > a/2).
* ``restart_shear``: ``"average"`` (default) F_x is re-laid as F_t is;
  ``"reset"`` the re-laid points start with F_x = 0 ("start afresh"; F_x is
  then conserved only on average, ⟨F_x⟩ = 0).
* ``restart_at``: ``"generations"`` (default) every n_D generations, the new
  lattice at the generation's nominal depth n·a/(2c0) (it keeps the
  generation spacing); ``"depth"`` each realisation restarts at the first
  generation whose mean depth reaches the next multiple of t_D, and the new
  lattice lies at that measured depth.

Each of the three keys absent (or at its default) is the plain scheme: the
kernels compile to what they were before the keys existed.
"""
from __future__ import annotations

import math
from typing import Literal, Optional

from pydantic import Field, field_validator

from grainstress.models.section import Section


RESTART_DEFAULTS = {"restart": "cic", "restart_shear": "average", "restart_at": "generations"}


class Characteristics(Section):
    """The characteristics-network scheme of section ``numerics`` (random symmetric model, eq. ``RW``)."""

    kind: Literal["characteristics"] = "characteristics"
    c0: float = Field(default=1.0, gt=0.0, le=1e3, description="bare speed of light c0 = tan φ")
    delta: float = Field(ge=0.0, lt=1.0, description="Δ: θ uniform in [-Δπ/4, Δπ/4]")
    restart_depth: Optional[float] = Field(default=None, gt=0.0, le=1e9,
                                           description="t_D in lattice spacings a; absent: never restart")
    restart: Optional[Literal["cic", "cic_staggered", "nearest", "nearest_conservative"]] = Field(
        default=None, description="restart reading: 'cic' (default; conservative linear deposit on the "
        "generation's sites), 'cic_staggered' (the same on the lattice shifted by a/2 every other restart), "
        "'nearest' (mean of the nearest old point on each side, not conservative), 'nearest_conservative' "
        "(each old point to its nearest site)")
    restart_shear: Optional[Literal["average", "reset"]] = Field(
        default=None, description="F_x of the re-laid points: 'average' (default, as F_t) or 'reset' (0)")
    restart_at: Optional[Literal["generations", "depth"]] = Field(
        default=None, description="'generations' (default: every round(2 c0 t_D) generations, at the nominal "
        "depth) or 'depth' (per realisation, when the generation's mean depth reaches the next multiple of t_D)")

    @field_validator("restart", "restart_shear", "restart_at", mode="before")
    @classmethod
    def _default_is_absent(cls, v, info):
        """The default reading given explicitly is the absent key (same scene, same hash, same kernels)."""
        return None if v == RESTART_DEFAULTS[info.field_name] else v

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

    @property
    def restart_reading(self) -> tuple[str, str, str]:
        """(restart, restart_shear, restart_at) with the defaults filled in."""
        return tuple(getattr(self, k) or v for k, v in RESTART_DEFAULTS.items())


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
    if m.restart_depth is None:
        for key in RESTART_DEFAULTS:
            if getattr(m, key) is not None:
                yield f"model.{key}: needs model.restart_depth (t_D: without it the network never restarts), got {getattr(m, key)!r}"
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
