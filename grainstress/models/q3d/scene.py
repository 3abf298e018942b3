"""The scene section of the scalar q-model on 2+1-D lattices (``model.kind = "q3d"``).

Rows are layers of ``silo.width`` × ``silo.width`` grains (periodic or open in x and y), stacked
``silo.height`` deep; every grain splits its weight among the N grains it rests on
(eq. ``liudiscret`` with N legs, in two horizontal dimensions: the generalisation the paper says
"can thus be (in principle) generalized to three dimensions").  The lattices
(:mod:`grainstress.formulae.lattice3d`):

* ``lattice = "square"``: square layers, each grain on the 2 × 2 grains below (N = 4);
* ``lattice = "triangular"``: triangular layers in the face-centred cubic (ABC) stacking, each
  grain in the hollow of the 3 grains below (N = 3).

The q families are those of the 2D model (``model.q``, :mod:`grainstress.models.qfamily.scene`),
with N set by the lattice.  2D-only options are refused with the key that asks for them: silo
walls, sandpiles, Edwards' bias (no such key here), the pressure profile, the outflow, full fields
and point overloads (the point response is ``observe.response``, with ``source`` and ``source_y``).
"""
from __future__ import annotations

from typing import Any, Literal

from pydantic import Field, model_validator

from grainstress.formulae.lattice3d import LATTICE_LEGS
from grainstress.models.qfamily.scene import QDistribution, Uniform, family_checks
from grainstress.models.section import Section

MAX_WIDTH = 4096          # a layer of at most 2^24 grains (the compiled kernels index a realisation with int32)
MAX_CORR_LAG = 64         # each lag vector of the half disc (~1.6 max_lag² of them) is one pass over the layer


class Q3Model(Section):
    """The scalar q-model on a 2+1-D lattice, eq. ``liudiscret`` with N = 4 (square) or 3 (triangular) legs."""

    kind: Literal["q3d"] = "q3d"
    lattice: Literal["square", "triangular"] = "square"
    q: QDistribution = Field(default_factory=Uniform)

    @model_validator(mode="before")
    @classmethod
    def _two_d_keys(cls, data: Any) -> Any:
        # keys of the 2D q-model that a 2+1-D one has no use for: say why, not just "unknown key"
        if isinstance(data, dict):
            if "legs" in data:
                raise ValueError("model.legs: the lattice sets N in 2+1 D (model.lattice = 'square': 4, "
                                 f"'triangular': 3), got legs = {data['legs']!r}")
            if "bias" in data:
                raise ValueError("model.bias: Edwards' biased model is a 2D option (model.kind = 'q', legs = 2)")
        return data

    @property
    def legs(self) -> int:
        """N: 4 on the square lattice, 3 on the triangular one."""
        return LATTICE_LEGS[self.lattice]


def q3_checks(s):
    """Cross checks of the 2+1-D q-model: the family on N legs, the layer's size, and the 2D-only options."""
    from grainstress.models.geometry import walls_refused

    N = s.model.legs
    yield from family_checks(s.model.q, N)
    W = s.silo.width
    if W > MAX_WIDTH:
        yield f"silo.width: must be <= {MAX_WIDTH} for model.kind = 'q3d' (layers of width x width grains), got {W}"
    yield from walls_refused(s, "q3d")
    if s.pile is not None:
        yield "pile: sandpiles are built on 2D rows (model.kind = 'q'); a 2+1-D silo has none"
    obs = s.observe
    for key, on in (("pressure", obs.pressure), ("outflow", obs.outflow), ("fields", obs.fields)):
        if on:
            yield (f"observe.{key}: is a 2D observable (model.kind = 'q'); 2+1-D layers record the profile, "
                   f"histogram, response and correlation")
    if s.load.overload.kind == "point":
        yield ("load.overload: a point overload names one column of a 2D row; for the point response of a "
               "2+1-D layer use observe.response (source, source_y)")
    c = obs.correlation
    if c is not None and c.max_lag > MAX_CORR_LAG:
        yield f"observe.correlation.max_lag: must be <= {MAX_CORR_LAG} for model.kind = 'q3d', got {c.max_lag}"
