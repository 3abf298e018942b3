"""Run options as value objects, decoded once where a scene is planned and carried by every plan
(with :class:`grainstress.backends.precision.Precision`, which the backends share).

* :class:`Overload` (``load.overload``): the top boundary condition with its numbers named, and the
  derived terms the kernels add to the top row (the same IEEE operations on every backend).

>>> Overload.of(type("L", (), {"overload": type("O", (), {"kind": "point", "column": 3, "magnitude": 2.0})()})())
Overload(kind='point', value=2.0, mean=0.0, column=3)
"""
from __future__ import annotations

import math
from dataclasses import dataclass



@dataclass(frozen=True)
class Overload:
    """The top load (``load.overload``): ``kind`` none | uniform | random | point.

    ``value``: B0 (uniform), A0 (random: the amplitude, ξ uniform with unit variance) or the
    magnitude (point); ``mean``: the random overload's mean; ``column``: the point load's column.
    """

    kind: str = "none"
    value: float = 0.0
    mean: float = 0.0
    column: int = -1

    @classmethod
    def of(cls, load) -> "Overload":
        ov = load.overload
        if ov.kind == "uniform":
            return cls("uniform", float(ov.B0))
        if ov.kind == "random":
            return cls("random", float(ov.A0), float(ov.mean))
        if ov.kind == "point":
            return cls("point", float(ov.magnitude), column=int(ov.column))
        return cls()

    @property
    def random(self) -> bool:
        """The overload draws a uniform per top grain (stream ``STREAM_OVERLOAD``)."""
        return self.kind == "random"

    @property
    def added(self) -> float:
        """What every top grain gets before the random part: B0, the random mean, or (at ``column``
        only) the point magnitude; 0 without an overload."""
        return {"none": 0.0, "uniform": self.value, "random": self.mean, "point": self.value}[self.kind]

    @property
    def amplitude(self) -> float:
        """A0·√3: the half-width of the random overload mean + A0·√3(2u - 1) (0 unless random)."""
        return self.value * math.sqrt(3.0) if self.kind == "random" else 0.0

    @property
    def point_column(self) -> int:
        """The point load's column, -1 unless a point load."""
        return self.column if self.kind == "point" else -1

    def mean_per_column(self, width: int) -> float:
        """The overload's mean per top grain (a point load spread over the width)."""
        if self.kind == "none":
            return 0.0
        return self.added / (width if self.kind == "point" else 1)

    def terms(self) -> tuple:
        """``(B0, A0·√3, mean, point column, point magnitude)``, each neutral when absent."""
        return (self.value if self.kind == "uniform" else 0.0, self.amplitude,
                self.mean if self.kind == "random" else 0.0, self.point_column,
                self.value if self.kind == "point" else 0.0)
