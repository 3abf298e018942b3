"""Scene sections of the tensorial model on 2+1-D lattices (``three_leg_3d``, ``random_symmetric_3d``).

Rows are layers of ``silo.width`` × ``silo.width`` grains stacked simply (each grain right above
one below: simple cubic or simple hexagonal, :mod:`grainstress.formulae.layer_stars`).  A grain
holds (F_t, F_x, F_y) = (σzz, σxz, σyz) and passes it to the grain below through a vertical leg
and to that grain's n in-layer neighbours through inclined legs at angle ψ (n = 4 with
``lattice = "square"``, 6 with ``"triangular"``): the emission rule of
:mod:`grainstress.models.tensorial3d.formulae.emission`, closed with σxx = σyy = η σzz, σxy = 0
(the paper's footnote on the 3D response).

======================  ======================================================================
kind                    coefficients
======================  ======================================================================
``three_leg_3d``        each leg carries the force along itself; a fraction p of F_t down the
                        vertical leg, p fixed or uniform in [0, p_M] per grain;
                        c0² = η = (1 - p)tan²ψ/2; stable for every p ∈ [0, 1] and every ψ
``random_symmetric_3d`` η = c0²(1 + v) per grain, v = σ√3(2u - 1) (eq. ``CRR`` in 2+1 D),
                        spreads d_t = ``spread_t``, d_h = ``spread_h``; stable iff
                        (τ/a)²·η ≤ d_t/4 + d_h·q_min at every η the noise reaches
                        (q_min = 1/4 square, 3/8 triangular: :mod:`.stability`)
======================  ======================================================================

Units: horizontal lengths in in-layer spacings a (x, y: column spacings), depth in rows τ,
speeds physical (tan ψ = a/τ is the lattice's cone per axis).  2D-only options are refused
with the key that asks for them: walls, sandpiles, the pressure profile, the outflow, full
fields, point overloads (the point response is ``observe.response``, with ``source`` and
``source_y``), the 2D noise blocks and spreads.
"""
from __future__ import annotations

import math
from typing import Annotated, Any, Literal, Union

from pydantic import Field, field_validator, model_validator

from grainstress.models.section import Section
from grainstress.models.tensorial3d import stability

MAX_WIDTH = 4096          # a layer of at most 2^24 grains (the compiled kernels index a realisation with int32)
MAX_CORR_LAG = 64         # each lag vector of the half disc (~1.6 max_lag² of them) is one pass over the layer
SQRT3 = math.sqrt(3.0)

# keys of the 2D tensorial kinds that mean nothing here, and what to write instead
_TWO_D_KEYS = {
    "spread_x": "the 2+1-D model's horizontal spread is model.spread_h",
    "corr_rows": "noise blocks are a 2D option (model.kind = 'random_symmetric' etc.); the 2+1-D noise is per grain",
    "corr_columns": "noise blocks are a 2D option (model.kind = 'random_symmetric' etc.); the 2+1-D noise is per grain",
    "distribution": "the 2+1-D noise law is uniform, v = sigma*sqrt(3)*(2u - 1)",
    "clip": "the 2+1-D noise law is uniform (nothing to clip)",
    "legs": "the lattice sets the legs (model.lattice = 'square': 4 + 1, 'triangular': 6 + 1)",
}


class _Layers(Section):
    lattice: Literal["square", "triangular"] = "square"
    tan_psi: float = Field(default=1.0, gt=0.0, le=1e3, description="a/τ, the lattice cone per axis")

    @model_validator(mode="before")
    @classmethod
    def _two_d_keys(cls, data: Any) -> Any:
        if isinstance(data, dict):
            for key, why in _TWO_D_KEYS.items():
                if key in data:
                    raise ValueError(f"model.{key}: not a key of model.kind = {data.get('kind')!r}: {why}")
        return data


class PFixed(Section):
    kind: Literal["fixed"] = "fixed"
    value: float = Field(ge=0.0, le=1.0)


class PUniform(Section):
    """p uniform in [0, p_max] per grain (as the 2D model's second scheme, fig. ``histo3leg``)."""

    kind: Literal["uniform"] = "uniform"
    p_max: float = Field(ge=0.0, le=1.0)


PDistribution = Annotated[Union[PFixed, PUniform], Field(discriminator="kind")]


class ThreeLeg3D(_Layers):
    """The three-leg model in 2+1 D: a vertical leg and 4 (square) or 6 (triangular) inclined legs.

    Each leg carries the force along itself; a fraction ``p`` of F_t goes down the vertical leg
    (a number, the same for every grain, or ``{kind = "uniform", p_max = ...}`` per grain).
    c0² = (1 - p)tan²ψ/2.  Without disorder the response to a point force is a ring of radius
    c0·t about the source (with a negative interior: the 2+1-D wave equation's, :mod:`.plan`).
    """

    kind: Literal["three_leg_3d"] = "three_leg_3d"
    p: PDistribution

    @field_validator("p", mode="before")
    @classmethod
    def _p_number(cls, v):
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            return {"kind": "fixed", "value": v}
        return v

    def stability_points(self) -> list[tuple[str, str, float, float, float]]:
        """(key, label, η, d_t, d_h) at the mean p and at the extreme p's the grains draw (η = (1 - p)tan²ψ/2,
        d_t = 1 - p, d_h = 1)."""
        t2 = self.tan_psi * self.tan_psi
        ps = [("the p of every grain", self.p.value)] if self.p.kind == "fixed" else \
            [("the mean p", 0.5 * self.p.p_max), ("p = 0", 0.0), ("p = p_max", self.p.p_max)]
        return [("model.p", label, 0.5 * (1.0 - p) * t2, 1.0 - p, 1.0) for label, p in ps]


class RandomSymmetric3D(_Layers):
    """η = c0²(1 + v) per grain (v uniform, standard deviation ``sigma``): the random symmetric model,
    eq. ``CRR``, with the closure σxx = σyy = η σzz.  ``spread_t``, ``spread_h`` (d_t, d_h ∈ [0, 1]) are
    the fractions of F_t and F_h sent down the inclined legs (the rest down the vertical leg)."""

    kind: Literal["random_symmetric_3d"] = "random_symmetric_3d"
    c0: float = Field(gt=0.0, le=1e3, description="the bare cone c0 = √η of the mean closure")
    sigma: float = Field(default=0.0, ge=0.0, le=10.0)
    spread_t: float = Field(default=1.0, ge=0.0, le=1.0)
    spread_h: float = Field(default=1.0, ge=0.0, le=1.0)

    def stability_points(self) -> list[tuple[str, str, float, float, float]]:
        """(key, label, η, d_t, d_h) at the mean η and at the extremes c0²(1 ± √3σ) of the noise."""
        c2, h = self.c0 * self.c0, SQRT3 * self.sigma
        sp = (self.spread_t, self.spread_h)
        return [("model.c0", "the mean coefficients", c2, *sp),
                ("model.sigma", "the least eta the noise reaches", c2 * (1.0 - h), *sp),
                ("model.sigma", "the largest eta the noise reaches", c2 * (1.0 + h), *sp)]


def tensorial3d_checks(s):
    """Cross checks of the 2+1-D tensorial model: the layer's size, the 2D-only options, stability."""
    from grainstress.models.geometry import rng_refused, walls_refused

    yield from rng_refused(s)
    yield from walls_refused(s, s.model.kind)
    W = s.silo.width
    if W > MAX_WIDTH:
        yield f"silo.width: must be <= {MAX_WIDTH} for model.kind = {s.model.kind!r} (layers of width x width grains), got {W}"
    if s.pile is not None:
        yield "pile: sandpiles are built on 2D rows (model.kind = 'q' and the 2D tensorial kinds); a 2+1-D silo has none"
    obs = s.observe
    for key, on in (("pressure", obs.pressure), ("outflow", obs.outflow), ("fields", obs.fields)):
        if on:
            yield (f"observe.{key}: is a 2D observable; 2+1-D layers record the profile, histogram, response "
                   f"and correlation")
    if s.load.overload.kind == "point":
        yield ("load.overload: a point overload names one column of a 2D row; for the point response of a "
               "2+1-D layer use observe.response (source, source_y)")
    c = obs.correlation
    if c is not None and c.max_lag > MAX_CORR_LAG:
        yield f"observe.correlation.max_lag: must be <= {MAX_CORR_LAG} for model.kind = {s.model.kind!r}, got {c.max_lag}"
    yield from _stability(s.model)


def _stability(m):
    """The first point of :meth:`stability_points` where the frozen-coefficient scheme is unstable, if any."""
    for key, label, eta, dt, dh in m.stability_points():
        why = stability.violation(m.lattice, eta, m.tan_psi, dt, dh)
        if why:
            yield f"{key}: unstable lattice scheme at {label}: {why}"
            return
