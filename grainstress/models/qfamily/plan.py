"""The q families as the kernels see them: name, parameters and draw layout (2D and 2+1 D).

Shared by the 2D q-model (:mod:`grainstress.models.q`) and the 2+1-D one
(:mod:`grainstress.models.q3d`): a grain of either draws the same uniforms, in the
same order, for the same family (``STREAM_Q``, draw index d < :attr:`QFamily.draws`),
and turns them into fractions with the same formulae (:mod:`grainstress.formulae.qsplit`,
bound per backend in :mod:`.numpy`, :mod:`.warp` and :mod:`.taichi` of this package).
"""
from __future__ import annotations

from dataclasses import dataclass

STREAM_Q = 0


@dataclass(frozen=True)
class QFamily:
    """A resolved q family: its name, parameters and draw layout.

    ``draws`` is the number of uniforms per grain; for ``arching`` draw 0
    decides whether the grain arches, draw 1 picks the binary leg, and draws
    2.. feed the base family.
    """

    name: str
    legs: int
    inv_gamma: float = 1.0
    lam: float = 1.0          # bounded mixing weight λ
    p_arch: float = 0.0
    base: "QFamily | None" = None
    sampler: str = "exponential"   # uniform/bounded, N >= 3: "exponential" or "spacings"

    @property
    def spacings(self) -> bool:
        """Whether the flat simplex point comes from N - 1 sorted uniforms (N >= 3 only)."""
        return self.sampler == "spacings" and self.name in ("uniform", "bounded") and self.legs > 2

    @property
    def draws(self) -> int:
        if self.name == "fixed":
            return 0
        if self.name == "binary":
            return 1
        if self.name == "uniform" and self.legs == 2:
            return 1
        if self.name == "bounded" and self.legs == 2:
            return 1
        if self.name == "arching":
            return 2 + self.base.draws
        if self.spacings:
            return self.legs - 1
        return self.legs

    @property
    def base_fraction(self) -> float:
        """(1 - λ)/N: the floor of every q in the ``bounded`` family."""
        return (1.0 - self.lam) / self.legs

    def describe(self) -> str:
        tag = self.name + ("[spacings]" if self.spacings else "")
        if self.name == "power":
            return f"power(gamma={1.0 / self.inv_gamma:g})"
        if self.name == "bounded":
            return f"{tag}(lambda={self.lam:g})"
        if self.name == "arching":
            return f"arching(p_arch={self.p_arch:g}, base={self.base.describe()})"
        return tag


def resolve_family(q, legs: int) -> QFamily:
    f = q.family
    if f == "power":
        return QFamily("power", legs, inv_gamma=1.0 / q.gamma)
    if f == "bounded":
        return QFamily("bounded", legs, lam=(q.q_max - 1.0 / legs) / (1.0 - 1.0 / legs), sampler=q.sampler)
    if f == "arching":
        return QFamily("arching", legs, p_arch=q.p_arch, base=resolve_family(q.base, legs))
    return QFamily(f, legs, sampler=getattr(q, "sampler", "exponential"))


def family_shape(f: QFamily) -> QFamily:
    """The family with its numbers zeroed: what the fractions' generated code depends on."""
    return QFamily(f.name, f.legs, base=family_shape(f.base) if f.base is not None else None,
                   sampler="spacings" if f.spacings else "exponential")


__all__ = ["QFamily", "resolve_family", "family_shape", "STREAM_Q"]
