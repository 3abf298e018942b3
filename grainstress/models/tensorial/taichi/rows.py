"""Design "rows" of the tensorial kernel: two launches per row, parallel over columns too.

For wide silos (few realisations of 10^4-10^7 columns) a thread per
realisation leaves cores or a GPU idle.  Each row is two launches whose
top-level loops Taichi runs one after the other: (1) ``observe`` the row, one
thread per realisation (:mod:`.tensorial_observe`, the same partials as the
sweep); (2) fill the varying coefficients, parallel over (realisation,
Philox block; band noises: their phases over (realisation, Philox call),
then their fields over (realisation, column)); (3) every child j, parallel
over (realisation, column), from its three parents (``child``: a parent's legs are recomputed by each
of its three children, the same pure function of the parent's state and
coefficients as in the sweep's window, hence the same bits); (4) the
outflow of the open sides.  Philox evaluations are counted with integer
atomics (exact in any order).
"""
import taichi as ti

from grainstress.models.tensorial.plan import TPlan
from grainstress.backends.taichi.prims import real_type
from grainstress.models.tensorial.taichi.spec import TSpec

nd = ti.types.ndarray


def make_trows(plan: TPlan, sp: TSpec, phys, observe_row, b_last: bool = False):
    real = real_type(plan.precision)
    SD = 2 if b_last else 1
    W, H, NBLK, NKB = sp.W, sp.H, sp.NBLK, sp.NKB
    ND = len(sp.noise_draws)
    NB, NBC = len(sp.band), sum(sp.band_calls)
    lt = plan.corr_rows
    random_p, outflow = plan.random_p, plan.outflow
    TOPD = phys.top_draws
    out_ch = [sp.w(n) for n in ("out_t_left", "out_t_right", "out_x_left", "out_x_right")] if outflow else []

    @ti.kernel
    def top(S: nd(dtype=real, ndim=SD), RC: nd(dtype=ti.i64, ndim=1), nb: ti.i32, r0: ti.i64, seed: ti.u32):
        for b, blk in ti.ndrange(nb, NBLK):
            phys.top_block(S, b, r0 + b, blk, seed)
            if ti.static(TOPD > 0):
                RC[b] += TOPD

    @ti.kernel
    def observe(S: nd(dtype=real, ndim=SD), PR: nd(dtype=ti.f64, ndim=3), PH: nd(dtype=ti.f64, ndim=3),
                PHC: nd(dtype=ti.i32, ndim=4), PC: nd(dtype=ti.f64, ndim=3), RS: nd(dtype=ti.f64, ndim=4),
                PP: nd(dtype=ti.f64, ndim=3), FW: nd(dtype=ti.f64, ndim=4), DX: nd(dtype=ti.i32, ndim=2),
                nb: ti.i32, r0: ti.i64, t: ti.i32, tt: ti.i32):
        for b in range(nb):
            observe_row(S, PR, PH, PHC, PC, RS, PP, FW, DX, b, r0 + b, t, tt)
            if ti.static(outflow):
                if t == H - 1:        # no parent row below the last: no outflow (as the sweep)
                    for k in ti.static(range(4)):
                        PR[b, tt, out_ch[k]] = 0.0

    @ti.kernel
    def step(S: nd(dtype=real, ndim=SD), CB: nd(dtype=real, ndim=SD), PR: nd(dtype=ti.f64, ndim=3),
             RC: nd(dtype=ti.i64, ndim=1), nb: ti.i32, r0: ti.i64, seed: ti.u32, t: ti.i32, tt: ti.i32):
        """Row t -> t + 1 (t < H - 1).  Top-level loops only: Taichi parallelises those, in order."""
        if ti.static(random_p):
            for b, blk in ti.ndrange(nb, NBLK):
                phys.p_block(CB, b, r0 + b, t, blk, seed)
                RC[b] += 1
        if ti.static(ND > 0):
            for b, kb in ti.ndrange(nb, NKB):
                if t % lt == 0:
                    phys.noise_block(CB, b, r0 + b, t, kb, seed)
                    RC[b] += ND
        if ti.static(NB > 0):      # band noises: the phases (one Philox call each), then the fields
            for b, c in ti.ndrange(nb, NBC):
                if t % lt == 0:
                    phys.band_block(CB, b, r0 + b, t, c, seed)
                    RC[b] += 1
            for b, i in ti.ndrange(nb, W):
                if t % lt == 0:
                    phys.band_column(CB, b, i)
        for b, j in ti.ndrange(nb, W):
            phys.child(S, CB, b, t, j)
        if ti.static(outflow):
            for b in range(nb):
                ol, orr, xl, xr = phys.outflow(S, CB, b, t)
                PR[b, tt, out_ch[0]] = ol
                PR[b, tt, out_ch[1]] = orr
                PR[b, tt, out_ch[2]] = xl
                PR[b, tt, out_ch[3]] = xr

    return top, observe, step
