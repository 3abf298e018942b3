"""The scene section of the scalar q-model in 2D (``model.kind = "q"``).

The q families (``model.q``) are shared with the 2+1-D model: :mod:`grainstress.models.qfamily.scene`.
"""
from __future__ import annotations

from typing import Literal, Optional

from pydantic import Field

# the q families are shared with the 2+1-D model; their names stay importable from here
from grainstress.models.qfamily.scene import (Arching, BaseFamily, Binary, Bounded, Fixed, Power,  # noqa: F401
                                             QDistribution, Uniform, family_checks)
from grainstress.models.section import Section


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
    yield from family_checks(q, N)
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
