"""Distributions of the transmission coefficients q of the scalar q-model.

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

from typing import Annotated, Literal, Optional, Union

from pydantic import Field

from grainstress.models.section import Section


class Uniform(Section):
    """Flat on the simplex: q = (E_0..E_{N-1})/ΣE with E_k = -ln u_k (N draws; 1 draw for N=2)."""

    family: Literal["uniform"] = "uniform"


class Power(Section):
    """q_k ∝ u_k^(1/γ): density ∝ q^(γ-1) near q = 0.  N draws."""

    family: Literal["power"] = "power"
    gamma: float = Field(gt=0.0, le=100.0, description="small-q exponent γ > 0")


class Bounded(Section):
    """q = λ·s + (1-λ)/N with s flat on the simplex; every q_k <= q_max < 1."""

    family: Literal["bounded"] = "bounded"
    q_max: float = Field(gt=0.0, lt=1.0, description="largest q, 1/N < q_max < 1")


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


class Bias(Section):
    """Edwards' biased scalar model (section 2.5, eq. ``epe``), N = 2 only.

    q± = (1 ± v)/2 with v = V0·sign(x - x_c) + noise·(2u - 1): the mean drift
    is V0·sign(x) lattice units a per row (a = half a column for N = 2), away
    from the axis x_c (the pile's centre, else the middle column); ``noise``
    is the usual disorder.  |v| <= V0 + noise <= 1 keeps every q in [0, 1].
    V0 < 1 <= c (the pile's edge speed, at least the lattice cone) also keeps
    the drift slower than the slope, as eq. ``eps`` needs (V0 < c).
    """

    V0: float = Field(gt=0.0, lt=1.0)
    noise: float = Field(default=0.0, ge=0.0, le=1.0)


class QModel(Section):
    """The scalar q-model (Chicago model), eq. ``liudiscret`` with N legs.

    N = 2 uses the staggered lattice of figure ``liufig``; odd N uses the
    centred children (i - (N-1)/2 ... i + (N-1)/2); even N > 2 is staggered
    like N = 2.
    """

    kind: Literal["q"] = "q"
    legs: int = Field(default=2, ge=2, le=16)
    q: QDistribution = Field(default_factory=Uniform)
    bias: Optional[Bias] = None


def q_checks(s):
    """Cross checks of the q-model: q_max above 1/N, Edwards' bias (N = 2, |v| <= 1, fixed q), and a
    sandpile within the lattice cone, in lattice units a = (N-1)/2 columns."""
    from grainstress.models.geometry import pile_checks

    N, q = s.model.legs, s.model.q
    fams = [q] + ([q.base] if q.family == "arching" else [])
    for i, f in enumerate(fams):
        if f.family == "bounded" and f.q_max <= 1.0 / N:
            key = "model.q.q_max" if i == 0 else "model.q.base.q_max"
            yield f"{key}: must be > 1/N = {1.0 / N:.6g} for N = {N} legs, got {f.q_max!r}"
    b = s.model.bias
    if b is not None:
        if N != 2:
            yield f"model.bias: Edwards' biased model is defined for legs = 2 (q± = (1 ± v)/2), got {N}"
        if b.V0 + b.noise > 1.0:
            yield (f"model.bias: V0 + noise must be <= 1 so that every q stays in [0, 1], got "
                   f"{b.V0!r} + {b.noise!r} = {b.V0 + b.noise!r}")
        if q.family != "fixed":
            yield ("model.q: with model.bias the disorder is bias.noise; set model.q = { family = 'fixed' }, "
                   f"got {q.family!r}")
    yield from pile_checks(s, a=(N - 1) / 2.0)
