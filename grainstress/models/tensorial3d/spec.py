"""What the compiled kernels (Warp, Taichi) of the 2+1-D tensorial model are specialised on.

:class:`T3Spec` holds only what changes the generated code: precision, the layer's width, the
star (lattice), sides, the three-leg or general leg rule, which coefficient is drawn per grain
(none, p or η), the response channel, the overload kind and the Philox rounds.  The numbers
(seed, tan ψ, spreads, ...) are run-time arguments of the kernels.
"""
from __future__ import annotations

from dataclasses import dataclass

from grainstress.formulae.uniform import COLUMNS_PER_CALL
from grainstress.models.tensorial3d.plan import STREAM_ETA, STREAM_P, T3Plan


@dataclass(frozen=True)
class T3Spec:
    precision: str
    width: int
    lattice: str
    periodic: bool
    parallel: bool          # three-leg rule h_k = tan ψ f_k
    random: str             # "" | "p" (three-leg p per grain) | "eta" (random symmetric η per grain)
    response: bool
    overload: str
    rng: str = "philox4x32-10"

    @property
    def K(self) -> int:
        """Columns served by one Philox call (and by one thread of the row step)."""
        return COLUMNS_PER_CALL[self.precision]

    @property
    def blocks(self) -> int:
        return -(-self.width // self.K)

    @property
    def components(self) -> int:
        """Values per grain of the loaded channel's state: F_t, F_x, F_y and, when drawn, the grain's
        coefficient (d_t or 2rη) for the row below."""
        return 4 if self.random else 3

    @property
    def stream(self) -> int:
        return STREAM_P if self.random == "p" else STREAM_ETA


def make_spec(plan: T3Plan) -> T3Spec:
    random = "p" if plan.random_p else "eta" if plan.random_eta else ""
    return T3Spec(precision=str(plan.precision), width=plan.width, lattice=plan.lattice, periodic=plan.periodic,
                  parallel=plan.parallel, random=random, response=plan.response, overload=plan.overload.kind,
                  rng=plan.rng)


__all__ = ["T3Spec", "make_spec"]
