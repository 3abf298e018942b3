"""Compile-time constants of the Taichi kernels, derived once from a :class:`QPlan`.

Everything here is a plain Python value that the kernels read through
``ti.static``: an effect the plan leaves out compiles to nothing.

Column tiles.  Row reductions (moments of w and u, the centroid sum, the
correlation sums) are computed per *tile* of ``TILE`` columns and then
merged in a fixed order: realisation, then tile.  The tiling depends on the
width only, so both kernel designs (:mod:`.sweep`, :mod:`.rows`) perform the
same floating-point operations in the same order and give the same bits,
whatever the batch size or thread count.
"""
from __future__ import annotations

from dataclasses import dataclass

from grainstress.backends.taichi.layout import TILE, channels, depth_slots, mean_overload
from grainstress.formulae.uniform import COLUMNS_PER_CALL
from grainstress.models.q.plan import QPlan
from grainstress.observables.moments import GRANULE
from grainstress.backends.contract import MAX_FIELDS



@dataclass(frozen=True)
class Spec:
    W: int
    H: int
    N: int
    K: int               # columns served by one Philox call (4 in float32, 2 in float64)
    D: int               # uniforms per grain (q draws)
    CH: int              # channels: 1 (w) or 2 (w and the response g)
    NBLK: int            # Philox blocks per row
    NT: int              # reduction tiles per row
    TB: int              # Philox blocks per tile
    # partial-result channels of PR (per realisation, row and tile)
    C_PROF: int          # profile mean, M2 at C_PROF, C_PROF+1 (or -1)
    C_CX: int            # centroid sum (or -1)
    C_OUT: int           # outflow left, right at C_OUT, C_OUT+1 (tile 0 only; or -1)
    NPR: int
    # accumulator channels of AD (per granule and depth)
    A_PROF: int
    A_CEN: int           # centroid mean, M2, centroid² mean, M2
    A_OUT: int           # outflow left mean, M2, right mean, M2
    NAD: int
    hist_slots: tuple    # sorted unique depths of each kind (slot = index, the reference's row order)
    corr_slots: tuple
    resp_slots: tuple
    mean_overload: float
    pres_slots: tuple = ()   # pressure depths; their w rows follow the response rows in RS/AR


def spec_of(plan: QPlan) -> Spec:
    W, N = plan.width, plan.legs
    K = COLUMNS_PER_CALL[plan.precision]
    nblk = -(-W // K)
    nt = -(-W // TILE)
    c_prof, c_cx, c_out, c = channels((plan.profile, 2), (plan.response, 1), (plan.outflow, 2))
    a_prof, a_cen, a_out, a = channels((plan.profile, 2), (plan.response, 4), (plan.outflow, 4))
    # Edwards' bias (family fixed): its noise is draw 0 of stream 0
    D = (1 if plan.bias_noise > 0 else 0) if plan.bias_v0 else plan.family.draws
    return Spec(W=W, H=plan.height, N=N, K=K, D=D, CH=2 if plan.response else 1,
                NBLK=nblk, NT=nt, TB=TILE // K, C_PROF=c_prof, C_CX=c_cx, C_OUT=c_out, NPR=c,
                A_PROF=a_prof, A_CEN=a_cen, A_OUT=a_out, NAD=a, mean_overload=mean_overload(plan),
                **depth_slots(plan))


__all__ = ["Spec", "spec_of"]
