"""Design "rows": one launch per row, parallel over (realisation, tile) pairs.

For wide silos (few realisations of 10^5-10^7 columns) a thread per
realisation leaves cores idle, so each row is one launch whose parallel
loops run over (realisation, tile of TILE columns): first every tile is
observed and emits its parents' leg amounts, then every tile gathers its
children (a second loop of the same launch, so that all amounts of the row
exist before any child reads its neighbours' parents).  On CUDA (``fine``)
emission runs per (realisation, Philox block) and gathering per
(realisation, column), to give the GPU enough threads.  The per-tile
partial results are the same as in :mod:`.sweep`, so both designs give the
same bits.
"""

import taichi as ti

from grainstress.models.q.plan import QPlan
from grainstress.backends.taichi.buffers import arg_types
from grainstress.backends.taichi.prims import real_type
from grainstress.backends.taichi.layout import TILE
from grainstress.models.q.taichi.spec import Spec



def make_rows(plan: QPlan, sp: Spec, phys, observe_tile, ix, fine: bool):
    real = real_type(plan.precision)
    W, H, NT, NBLK, D, TB = sp.W, sp.H, sp.NT, sp.NBLK, sp.D, sp.TB
    TOPD = phys.top_draws
    A = arg_types(real, ix.state_ndim)
    outflow, C_OUT = plan.outflow, sp.C_OUT

    @ti.kernel
    def top(S: A.S, RC: A.RC, nb: ti.i32, r0: ti.i64, seed: ti.u32):
        for b, blk in ti.ndrange(nb, NBLK):
            phys.top_block(S, b, r0 + b, blk, seed)
            if ti.static(TOPD > 0):
                RC[ix.ix2(b, blk // TB)] += TOPD

    @ti.kernel
    def row(S: A.S, T: A.T, PR: A.PR, PH: A.PH, PC: A.PC, RS: A.RS, FW: A.FW, HC: A.HC, RC: A.RC, DX: A.DX,
            nb: ti.i32, r0: ti.i64, seed: ti.u32, t: ti.i32, tt: ti.i32, spread: ti.i32):
        if ti.static(fine):
            for b, tl in ti.ndrange(nb, NT):
                observe_tile(S, PR, PH, PC, RS, FW, HC, DX, b, r0 + b, t, tt, tl)
            for b, blk in ti.ndrange(nb, NBLK):
                if t < H - 1:
                    phys.emit_block(S, T, b, r0 + b, t, blk, seed)
                    if ti.static(D > 0):
                        RC[ix.ix2(b, blk // TB)] += D
            for b, i in ti.ndrange(nb, W):
                if t < H - 1:
                    phys.gather_child(S, T, b, t, i)
        else:   # CPU: one item per (realisation, tile), spread over Taichi's 512-iteration tasks
            for q in range(nb * NT * spread):
                if q % spread == 0:
                    b = q // (NT * spread)
                    tl = q // spread - b * NT
                    observe_tile(S, PR, PH, PC, RS, FW, HC, DX, b, r0 + b, t, tt, tl)
                    if t < H - 1:
                        blk_a = tl * TB
                        blk_b = ti.min(blk_a + TB, NBLK)
                        for blk in range(blk_a, blk_b):
                            phys.emit_block(S, T, b, r0 + b, t, blk, seed)
                        RC[ix.ix2(b, tl)] += D * (blk_b - blk_a)
            for q in range(nb * NT * spread):
                if q % spread == 0:
                    b = q // (NT * spread)
                    tl = q // spread - b * NT
                    if t < H - 1:
                        for i in range(tl * TILE, ti.min(W, tl * TILE + TILE)):
                            phys.gather_child(S, T, b, t, i)
        if ti.static(outflow):
            for b in range(nb):
                if t < H - 1:
                    left, right = phys.outflow(T, b, t)
                    PR[ix.ix4(b, tt, 0, C_OUT)] = left
                    PR[ix.ix4(b, tt, 0, C_OUT + 1)] = right

    return top, row
