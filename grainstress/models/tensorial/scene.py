"""Scene sections of the tensorial models (paper sections 3-5).

State per grain: the two force components (F_t, F_x) = (σzz, σxz) it passes
to its three children (fig. ``threeleg``).  Every kind below is a special
case of the generalised de Gennes equations ``equiF1bis``/``equiF2bis``,

    ∂_t F_t + ∂_x [η'·F_x + μ'·F_t] = ρ,     ∂_t F_x + ∂_x [η·F_t + μ·F_x] = 0,

discretised by the conservative emission rule of
:mod:`grainstress.models.tensorial.formulae.emission` on a lattice of spacing a across and τ
down, tan ψ = a/τ (``tan_psi``).  Units: x in column spacings a, depth in
rows τ; speeds c = dx/dt are physical (x and t in the same length unit), so
the lattice cone is c = tan ψ and a speed c moves c/tan ψ columns per row.

====================  =============================================================
kind                  coefficients (v, v1, v2: zero-mean noises of amplitude σ)
====================  =============================================================
``three_leg``         d_t = 1 - p, d_x = 1, η' = 1, η = (1 - p)tan²ψ, μ = μ' = 0;
                      p fixed or uniform in [0, p_M] per grain (eqs. ``wemicro1/2``)
``de_gennes``         η, η', μ, μ' each constant, random, or ``side`` (μ·sign(x))
``random_symmetric``  η = c0²(1 + v), η' = 1, μ = μ' = 0 (eqs. ``CRR``, ``RW``)
``mu_model``          η = c0², η' = 1, μ = c0·v, μ' = 0, or μ' = c0·v, μ = 0 (``cas1et4``)
``double_scalar``     μ = μ' = c0·v1, η' = η/c0² = 1 + v2 (eqs. ``msc1``, ``msc2``)
====================  =============================================================

``no_tension`` (every kind; absent or ``"off"`` by default): ``"open_legs"`` or ``"arch"``, a
rule for a leg that would carry a tensile vertical force (the paper's "additional rule ... if
the weight becomes locally negative", section ``numerics``), both conservative, written in
:mod:`grainstress.models.tensorial.formulae.emission`.  It needs a top row F_t >= 0 (checked).

Stability (:mod:`grainstress.models.tensorial.stability`) is enforced by scene
validation: for the mean coefficients and for every corner of the box of
extreme values of the noises.  That is why the gaussian law is clipped
(``clip`` standard deviations, default 3): an unclipped gaussian would
break any bound with positive probability.
"""
from __future__ import annotations

import math
from typing import Annotated, Literal, Optional, Union

from pydantic import Field, field_validator

from grainstress.models.tensorial.stability import Point, box_points, violation
from grainstress.models.section import Section

COEFFICIENTS = ("eta", "eta_prime", "mu", "mu_prime")
Law = Literal["uniform", "gaussian", "angle", "band"]
MODES_DOC = ("distribution = 'band': the number M of Fourier modes of the band-limited noise, wavenumbers "
             "2*pi*n/width for n = 1..M (cutoff Lambda = 2*pi*M/width)")
DEFAULT_CLIP = 3.0
_BIG = 1e6


class Constant(Section):
    """The same value on every grain."""

    kind: Literal["constant"] = "constant"
    value: float = Field(ge=-_BIG, le=_BIG)


class Random(Section):
    """c = mean + scale·v per grain, v of the ``distribution`` law with amplitude ``sigma``.

    ``scale`` defaults to ``mean`` (relative noise c = mean·(1 + v), eq. ``CRR``);
    give it when mean = 0 (e.g. μ = c0·v: mean = 0, scale = c0).  ``sigma`` is
    the standard deviation of v (uniform, gaussian, band) or the paper's Δ (angle).
    ``band`` is the band-limited field of :func:`grainstress.models.tensorial.formulae.noise.noise_band`:
    ``modes`` random-phase Fourier modes across the row, smooth over width/modes columns, drawn
    once per block of ``corr_rows`` rows (issue 17, part 2: the noise of eq. ``coeff1``'s regime).
    ``shares`` names another random coefficient whose uniforms this one reuses,
    so that both see the same noise (the double-scalar model's η and η').
    """

    kind: Literal["random"] = "random"
    mean: float = Field(ge=-_BIG, le=_BIG)
    sigma: float = Field(ge=0.0, le=10.0)
    distribution: Law = "uniform"
    scale: Optional[float] = Field(default=None, ge=-_BIG, le=_BIG)
    clip: Optional[float] = Field(default=None, gt=0.0, le=10.0)
    shares: Optional[Literal["eta", "eta_prime", "mu", "mu_prime"]] = None
    modes: Optional[int] = Field(default=None, ge=1, le=1 << 20, description=MODES_DOC)

    @property
    def amplitude(self) -> float:
        return self.mean if self.scale is None else self.scale

    @property
    def zmax(self) -> float:
        return DEFAULT_CLIP if self.clip is None else self.clip

    def v_range(self) -> tuple[float, float]:
        """(v at u -> 0, v at u -> 1): the extreme values of the noise (both laws are increasing in u)."""
        if self.distribution == "uniform":
            h = self.sigma * math.sqrt(3.0)
            return -h, h
        if self.distribution == "gaussian":
            return -self.sigma * self.zmax, self.sigma * self.zmax
        if self.distribution == "band":         # |Σ of M unit cosines| <= M: |v| <= σ√(2M)
            h = self.sigma * math.sqrt(2.0 * (self.modes or 1))
            return -h, h
        a = 0.25 * math.pi * self.sigma
        return math.tan(0.25 * math.pi - a) ** 2 - 1.0, math.tan(0.25 * math.pi + a) ** 2 - 1.0

    def v_mean(self) -> float:
        """E[v]: 0 for uniform, clipped gaussian and band; (tan(π/4+a) - tan(π/4-a))/(2a) - 2, a = Δπ/4, for angle."""
        if self.distribution != "angle" or self.sigma == 0.0:
            return 0.0
        a = 0.25 * math.pi * self.sigma
        return (math.tan(0.25 * math.pi + a) - math.tan(0.25 * math.pi - a)) / (2.0 * a) - 2.0

    def value_at(self, v: float) -> float:
        return self.mean + self.amplitude * v


class Side(Section):
    """μ·sign(x - centre): the texture of a sandpile depends on its side (ref. [FPA])."""

    kind: Literal["side"] = "side"
    value: float = Field(ge=-_BIG, le=_BIG)
    centre: Optional[int] = Field(default=None, ge=0, description="column of x = 0; default width // 2")


Coefficient = Annotated[Union[Constant, Random, Side], Field(discriminator="kind")]


NoTension = Optional[Literal["off", "open_legs", "arch"]]     # "off" is read as None (the absent key)
NO_TENSION_DOC = ("no-tension rule for legs that would carry a tensile vertical force (issue 17): 'open_legs' "
                  "(the leg opens, the load is re-emitted through the remaining legs) or 'arch' (the grain rests "
                  "on the opposite outer leg); 'off' or absent: none (formulae/emission.py)")


def _no_tension_off(v):
    """``"off"`` means no rule, as an absent key does."""
    return None if v == "off" else v


def _number_is_constant(v):
    """A bare number means a constant coefficient."""
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return {"kind": "constant", "value": v}
    return v


class _Lattice(Section):
    """Keys shared by the de Gennes family: lattice aspect, bare spreading, noise correlation.

    ``spread_t``/``spread_x`` are d_t, d_x: the fraction of each component sent
    to the outer legs (the rest goes down the middle leg).  The noise is drawn
    once per block of ``corr_columns`` × ``corr_rows`` grains (correlation
    lengths ℓ_x, ℓ_t in lattice units, eq. after ``RW``).  With ℓ_t = 1 the
    coefficients of a row are independent of the forces they act on (Itô,
    like eq. ``Q2``): the *averaged* response is then exactly that of the mean
    coefficients; ℓ_t > 1 is what renormalises the cone (eq. ``coeff1``).
    """

    tan_psi: float = Field(default=1.0, gt=0.0, le=1e3, description="a/τ, the lattice cone")
    spread_t: float = Field(default=1.0, ge=0.0, le=1.0)
    spread_x: float = Field(default=1.0, ge=0.0, le=1.0)
    corr_rows: int = Field(default=1, ge=1, le=1 << 24)
    corr_columns: int = Field(default=1, ge=1, le=1 << 26)
    no_tension: NoTension = Field(default=None, description=NO_TENSION_DOC)
    antithetic: bool = Field(default=False, description=(
        "distribution = 'band': realisations 2k and 2k + 1 see opposite noises v and -v (every phase shifted by "
        "1/2), so that the first order in the noise cancels within each pair of a granule; the ensemble's law is "
        "unchanged, and errors from the spread between realisations stay conservative for linear statistics"))

    @field_validator("no_tension", mode="before")
    @classmethod
    def _no_tension(cls, v):
        return _no_tension_off(v)

    def coefficients(self) -> dict:
        raise NotImplementedError


class DeGennes(_Lattice):
    """The generalised wave equations ``equiF1bis``/``equiF2bis`` with explicit coefficients.

    Each of ``eta``, ``eta_prime``, ``mu``, ``mu_prime`` is a number (constant),
    ``{kind = "random", mean, sigma, distribution, ...}`` or
    ``{kind = "side", value}`` (μ·sign(x), the case of ref. [FPA]).
    """

    kind: Literal["de_gennes"] = "de_gennes"
    eta: Coefficient
    eta_prime: Coefficient = Field(default_factory=lambda: Constant(value=1.0))
    mu: Coefficient = Field(default_factory=lambda: Constant(value=0.0))
    mu_prime: Coefficient = Field(default_factory=lambda: Constant(value=0.0))

    @field_validator(*COEFFICIENTS, mode="before")
    @classmethod
    def _numbers(cls, v):
        return _number_is_constant(v)

    def coefficients(self) -> dict:
        return {n: getattr(self, n) for n in COEFFICIENTS}


class _Preset(_Lattice):
    c0: float = Field(gt=0.0, le=1e3, description="the bare cone c0 = tan φ")
    distribution: Law = "uniform"
    clip: Optional[float] = Field(default=None, gt=0.0, le=10.0, description="gaussian: |z| <= clip")
    modes: Optional[int] = Field(default=None, ge=1, le=1 << 20, description=MODES_DOC)


class RandomSymmetric(_Preset):
    """η = c0²(1 + v), η' = 1, μ = μ' = 0: the random symmetric model, eqs. ``CRR``, ``RW``."""

    kind: Literal["random_symmetric"] = "random_symmetric"
    sigma: float = Field(ge=0.0, le=10.0)

    def coefficients(self) -> dict:
        c2 = self.c0 * self.c0
        return {"eta": Random(mean=c2, sigma=self.sigma, distribution=self.distribution, clip=self.clip,
                              modes=self.modes),
                "eta_prime": Constant(value=1.0), "mu": Constant(value=0.0), "mu_prime": Constant(value=0.0)}


class MuModel(_Preset):
    """η = c0², η' = 1 and μ = c0·v, μ' = 0 (``on = "mu"``) or vice versa: eqs. ``cas1et4``."""

    kind: Literal["mu_model"] = "mu_model"
    sigma: float = Field(ge=0.0, le=10.0)
    on: Literal["mu", "mu_prime"] = "mu"

    def coefficients(self) -> dict:
        out = {"eta": Constant(value=self.c0 * self.c0), "eta_prime": Constant(value=1.0),
               "mu": Constant(value=0.0), "mu_prime": Constant(value=0.0)}
        out[self.on] = Random(mean=0.0, scale=self.c0, sigma=self.sigma, distribution=self.distribution,
                              clip=self.clip, modes=self.modes)
        return out


class DoubleScalar(_Preset):
    """μ = μ' = c0·v1, η' = 1 + v2, η = c0²(1 + v2): σ± = c0F_t ± F_x decouple (eqs. ``msc1``, ``msc2``).

    The decoupling is exact on the lattice when spread_t = spread_x (checked).
    """

    kind: Literal["double_scalar"] = "double_scalar"
    sigma1: float = Field(ge=0.0, le=10.0, description="amplitude of v1 (the μ noise)")
    sigma2: float = Field(ge=0.0, le=10.0, description="amplitude of v2 (the η noise)")

    def coefficients(self) -> dict:
        law = dict(distribution=self.distribution, clip=self.clip, modes=self.modes)
        return {"mu": Random(mean=0.0, scale=self.c0, sigma=self.sigma1, **law),
                "mu_prime": Random(mean=0.0, scale=self.c0, sigma=self.sigma1, shares="mu", **law),
                "eta_prime": Random(mean=1.0, sigma=self.sigma2, **law),
                "eta": Random(mean=self.c0 * self.c0, sigma=self.sigma2, shares="eta_prime", **law)}


class PFixed(Section):
    kind: Literal["fixed"] = "fixed"
    value: float = Field(ge=0.0, le=1.0)


class PUniform(Section):
    """p uniform in [0, p_max] per grain (the second scheme of section ``numerics``, fig. ``histo3leg``)."""

    kind: Literal["uniform"] = "uniform"
    p_max: float = Field(ge=0.0, le=1.0)


PDistribution = Annotated[Union[PFixed, PUniform], Field(discriminator="kind")]


class ThreeLeg(Section):
    """The three-leg model, eqs. ``wemicro1``/``wemicro2``, written as each parent's emission.

    A fraction p of F_t goes down the middle leg, the rest down the two outer
    legs at angle ψ, each leg carrying only the force component parallel to
    it.  ``p`` is a number (the same for every grain) or
    ``{kind = "uniform", p_max = ...}``.  c0² = (1 - p)tan²ψ.  Stable for every
    p and ψ (:mod:`grainstress.models.tensorial.stability`).
    """

    kind: Literal["three_leg"] = "three_leg"
    tan_psi: float = Field(default=1.0, gt=0.0, le=1e3)
    p: PDistribution
    no_tension: NoTension = Field(default=None, description=NO_TENSION_DOC)

    @field_validator("p", mode="before")
    @classmethod
    def _p_number(cls, v):
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            return {"kind": "fixed", "value": v}
        return v

    @field_validator("no_tension", mode="before")
    @classmethod
    def _no_tension(cls, v):
        return _no_tension_off(v)

    def coefficients(self) -> dict:
        t2 = self.tan_psi * self.tan_psi
        p = self.p.value if self.p.kind == "fixed" else 0.0
        return {"eta": Constant(value=(1.0 - p) * t2), "eta_prime": Constant(value=1.0),
                "mu": Constant(value=0.0), "mu_prime": Constant(value=0.0)}


# -- cross checks ---------------------------------------------------------------

def stability_points(model) -> tuple[list[Point], list[Point]]:
    """(points of the mean coefficients, points at the corners of the noise box) to check."""
    if model.kind == "three_leg":
        t2 = model.tan_psi * model.tan_psi
        ps = [model.p.value] if model.p.kind == "fixed" else [0.5 * model.p.p_max]
        corners = [] if model.p.kind == "fixed" else [0.0, model.p.p_max]

        def pt(p):
            return Point((1.0 - p) * t2, 1.0, 0.0, 0.0, 1.0 - p, 1.0)
        return [pt(p) for p in ps], [pt(p) for p in corners]
    coefs = model.coefficients()
    spreads = (model.spread_t, model.spread_x)
    mean, base, axes = {}, {}, []
    for name, c in coefs.items():
        if c.kind == "constant":
            mean[name] = base[name] = c.value
        elif c.kind == "side":
            mean[name] = 0.0
            axes.append([{name: -c.value}, {name: 0.0}, {name: c.value}])
        else:
            mean[name] = c.value_at(c.v_mean())
    for name, c in coefs.items():
        if c.kind == "random" and c.shares is None:
            users = [(n, d) for n, d in coefs.items() if d.kind == "random" and (n == name or d.shares == name)]
            axes.append([{n: d.value_at(d.v_range()[end]) for n, d in users} for end in (0, 1)])
    mean_pt = Point(mean["eta"], mean["eta_prime"], mean["mu"], mean["mu_prime"], *spreads)
    return [mean_pt], (box_points(axes, base, spreads) if axes else [])


def _keys(kind: str, name: str) -> tuple[str, str]:
    """(key of the coefficient's table, key of its amplitude) as the user wrote them."""
    if kind == "de_gennes":
        return f"model.{name}", f"model.{name}.sigma"
    if kind == "double_scalar":
        return "model", "model.sigma1" if name in ("mu", "mu_prime") else "model.sigma2"
    return "model", "model.sigma"


def tensorial_checks(s):
    """Cross checks of a tensorial model: walls and Philox-7 refused, a sandpile within the lattice cone
    (a = 1 column: the legs reach one column per row), coefficient laws, noise sharing, texture, stability."""
    from grainstress.models.geometry import pile_checks, rng_refused, walls_refused

    yield from rng_refused(s)
    yield from walls_refused(s, s.model.kind)
    yield from pile_checks(s, a=1.0)
    yield from _no_tension_checks(s)
    yield from _coefficient_checks(s)


def _no_tension_checks(s):
    """A no-tension rule needs F_t >= 0 on the top row (then every leg and every F_t below is >= 0)."""
    if s.model.no_tension is None:
        return
    ov, wg = s.load.overload, s.load.grain_weight
    if ov.kind == "uniform":
        key, what, least = "load.overload.B0", "B0", ov.B0
    elif ov.kind == "random":
        key, what, least = "load.overload.mean", "mean - sqrt(3)·A0", ov.mean - math.sqrt(3.0) * ov.A0
    elif ov.kind == "point":
        key, what, least = "load.overload.magnitude", "magnitude", ov.magnitude
    else:
        return
    if wg + least < 0.0:
        yield (f"{key}: must keep the top row's F_t = load.grain_weight + overload >= 0 with model.no_tension = "
               f"{s.model.no_tension!r} (a rule for tensile legs starts from compressive loads), got "
               f"grain_weight + {what} = {wg + least:g}")


def _coefficient_checks(s):
    m, W = s.model, s.silo.width
    if m.kind != "three_leg":
        coefs = m.coefficients()
        seen = set()
        for name, c in coefs.items():
            key, amp = _keys(m.kind, name)
            probs = []
            if c.kind == "random":
                if c.scale is None and c.mean == 0.0:
                    probs.append(f"{key}.scale: must be given when {key}.mean = 0 (sigma is relative to the "
                                 f"mean unless a scale is given), got none")
                if c.distribution == "angle" and c.sigma >= 1.0:
                    probs.append(f"{amp}: must be < 1 for distribution = 'angle' (theta = ±sigma·pi/4 must "
                                 f"stay inside ±pi/4), got {c.sigma!r}")
                mkey = "model.modes" if key == "model" else f"{key}.modes"
                if c.distribution == "band":
                    top = (W - 1) // 2
                    if c.modes is None or c.modes > top:
                        probs.append(f"{mkey}: must be in [1, {top}] for distribution = 'band' (wavenumbers "
                                     f"2*pi*n/width below the lattice's pi, silo.width = {W}), got {c.modes}")
                    if m.corr_columns != 1:
                        probs.append(f"model.corr_columns: must be 1 for distribution = 'band' (the band-limited "
                                     f"field sets its own smoothness across the row), got {m.corr_columns}")
                elif c.modes is not None:
                    probs.append(f"{mkey}: only applies to distribution = 'band', got distribution = "
                                 f"{c.distribution!r}")
                if c.clip is not None and c.distribution != "gaussian":
                    probs.append(f"{key}.clip: only applies to distribution = 'gaussian', got distribution = "
                                 f"{c.distribution!r}")
                if c.shares is not None:
                    t = coefs[c.shares]
                    if c.shares == name:
                        probs.append(f"{key}.shares: must name another coefficient, got {c.shares!r}")
                    elif t.kind != "random" or t.shares is not None:
                        probs.append(f"{key}.shares: must name a random coefficient that draws its own noise, "
                                     f"got {c.shares!r} (kind {t.kind!r}"
                                     f"{', itself shared' if t.kind == 'random' else ''})")
                    elif (t.distribution, t.zmax, t.modes) != (c.distribution, c.zmax, c.modes):
                        probs.append(f"{key}.shares: must name a coefficient of the same distribution, clip and modes, "
                                     f"got {c.shares!r} ({t.distribution}, clip {t.zmax:g}) for "
                                     f"{c.distribution}, clip {c.zmax:g}")
            if c.kind == "side" and c.centre is not None and c.centre >= W:
                probs.append(f"{key}.centre: must be in [0, {W - 1}] (silo.width = {W}), got {c.centre}")
            for msg in probs:
                if msg not in seen:
                    seen.add(msg)
                    yield msg
        if m.corr_columns > W:
            yield f"model.corr_columns: must be <= silo.width = {W}, got {m.corr_columns}"
        if m.antithetic and not any(c.kind == "random" and c.distribution == "band" for c in coefs.values()):
            yield ("model.antithetic: only applies to a noise of distribution = 'band' (its phases shift by 1/2 to "
                   "give -v), got none")
        if m.kind == "double_scalar" and m.spread_x != m.spread_t:
            yield (f"model.spread_x: must equal model.spread_t = {m.spread_t!r} (the double-scalar "
                   f"decoupling of eq. msc1 is exact on the lattice only then), got {m.spread_x!r}")
        if seen:
            return
    means, corners = stability_points(m)
    r = 1.0 / m.tan_psi
    for label, pts in (("the mean coefficients", means), ("the extreme values of the random coefficients", corners)):
        for pt in pts:
            why = violation(pt, r)
            if why:
                yield f"model: unstable lattice scheme at {label}: {why}"
                return
