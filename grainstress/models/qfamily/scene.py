"""Distributions of the transmission coefficients q of the scalar q-model (2D and 2+1 D).

Shared by ``model.kind = "q"`` (:mod:`grainstress.models.q`) and ``"q3d"``
(:mod:`grainstress.models.q3d`): the ``model.q`` table is the same in both.

Each grain splits its weight w among its N downward legs with fractions
q_0..q_{N-1}, Σ_k q_k = 1 (eq. ``liudiscret`` generalised to N legs).
The families below differ in their support and in how the density behaves
near q = 0 (which sets the small-w behaviour of P(w)) and near the largest
attainable q (which sets the large-w tail, section 2.1 of the paper).

=========  ==========================================  ==================  =======================
family     definition                                   small q             largest q / tail
=========  ==========================================  ==================  =======================
uniform    flat on the simplex (Dirichlet(1,...,1))     density ~ const     q -> 1: P*(w) Gamma(N)
power      q_k ∝ u_k^(1/γ), u_k uniform, normalised     density ~ q^(γ-1)   q -> 1: exponential
bounded    q = λ s + (1-λ)/N, s flat on the simplex     q >= (1-λ)/N > 0    q <= q_max: ln P ~ -w^β
binary     one leg, chosen uniformly, carries all       q in {0, 1}         power law, α = 4/3 (N=2)
fixed      q = 1/N                                      no disorder         δ-peaked P(w)
arching    binary with probability p_arch, else base    mixture             mixture
=========  ==========================================  ==================  =======================

``bounded`` uses λ = (q_max - 1/N)/(1 - 1/N), so that the vertices of the
simplex map exactly to q_max; the tail exponent is then
β = ln N / ln(N q_max) (eq. after ``exptail``).  ``power`` with γ = 1 is the
normalised-uniform family, *not* the flat simplex; its density near q = 0
is ∝ q^(γ-1), which is what sets P*(w) ~ w^(-α), α = 1 - Nγ.
"""
from __future__ import annotations

from typing import Annotated, Literal, Union

from pydantic import Field

from grainstress.models.section import Section

SAMPLER = Field("exponential", description=(
    "how a flat simplex point is drawn for N >= 3: 'exponential' (E_k = -ln u_k normalised, N draws) or "
    "'spacings' (the gaps of N - 1 sorted uniforms, N - 1 draws and no logarithm); the same law, other "
    "streams; N = 2 draws q_0 = u either way"))


class Uniform(Section):
    """Flat on the simplex: q = (E_0..E_{N-1})/ΣE with E_k = -ln u_k (N draws; 1 draw for N=2), or with
    ``sampler = "spacings"`` the gaps of N - 1 sorted uniforms (N - 1 draws)."""

    family: Literal["uniform"] = "uniform"
    sampler: Literal["exponential", "spacings"] = SAMPLER


class Power(Section):
    """q_k ∝ u_k^(1/γ): density ∝ q^(γ-1) near q = 0.  N draws."""

    family: Literal["power"] = "power"
    gamma: float = Field(gt=0.0, le=100.0, description="small-q exponent γ > 0")


class Bounded(Section):
    """q = λ·s + (1-λ)/N with s flat on the simplex; every q_k <= q_max < 1."""

    family: Literal["bounded"] = "bounded"
    q_max: float = Field(gt=0.0, lt=1.0, description="largest q, 1/N < q_max < 1")
    sampler: Literal["exponential", "spacings"] = SAMPLER


class Binary(Section):
    """A grain rests entirely on one uniformly chosen leg (1 draw)."""

    family: Literal["binary"] = "binary"


class Fixed(Section):
    """q_k = 1/N for every grain: no disorder, no random draw."""

    family: Literal["fixed"] = "fixed"


BaseFamily = Annotated[Union[Uniform, Power, Bounded, Fixed], Field(discriminator="family")]


class Arching(Section):
    """With probability p_arch the grain is ``binary``, otherwise it follows ``base``.

    The arching generalisation of the Chicago model (ref. [CB] of the paper):
    sites with q_+ = 1, q_- = 0 raise the density of small weights.
    Draws: 1 (arch or not) + 1 (binary leg) + the base family's draws.
    """

    family: Literal["arching"] = "arching"
    p_arch: float = Field(ge=0.0, le=1.0, description="probability that a grain arches")
    base: BaseFamily = Field(default_factory=Uniform)


QDistribution = Annotated[
    Union[Uniform, Power, Bounded, Binary, Fixed, Arching], Field(discriminator="family")
]


def family_checks(q, legs: int):
    """``key: message`` lines for a q family that ``legs`` legs cannot carry (bounded: q_max > 1/N)."""
    fams = [q] + ([q.base] if q.family == "arching" else [])
    for i, f in enumerate(fams):
        if f.family == "bounded" and f.q_max <= 1.0 / legs:
            key = "model.q.q_max" if i == 0 else "model.q.base.q_max"
            yield f"{key}: must be > 1/N = {1.0 / legs:.6g} for N = {legs} legs, got {f.q_max!r}"
