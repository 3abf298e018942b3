"""Design "sweep": one thread per realisation sweeps a chunk of rows inside one launch.

For narrow silos (the many-silos x 32-64 columns shape) the whole state of
a realisation, rows t and t+1, is a few hundred bytes that stay in the
thread's L1 cache: each row is observed, then emitted and gathered in one
pass (:mod:`.window`), and a batch of realisations costs one launch per
chunk of rows (chunks only bound the memory of the per-row partial
results).  The parallel loop is over realisations; rows, tiles and columns
are serial inside it.

Work distribution on the CPU: Taichi 1.7 cuts a parallel range into tasks
of at least 512 iterations (``cpu_block_dim_adaptive``), so a batch of fewer
than ~1000 realisations would run on one thread.  The loop therefore runs
over ``nb * spread`` iterations of which every ``spread``-th does a whole
realisation (:func:`spread_for`): each task then holds about one
realisation, and idle iterations cost ~1 ns each.

Design ``reg`` (:mod:`.register`) is this sweep with the row in registers:
``register`` then carries its row functions (``rows``: even and odd t) and the row's load, store and
``observed`` test, and a row goes to memory only where an observer reads it.
"""
import taichi as ti

from grainstress.models.q.plan import QPlan
from grainstress.backends.taichi.buffers import arg_types
from grainstress.backends.taichi.prims import real_type
from grainstress.models.q.taichi.spec import Spec

def make_sweep(plan: QPlan, sp: Spec, phys, observe_tile, ix, grain: int, window_row=None, register=None):
    real = real_type(plan.precision)
    W, H, NT, NBLK, D = sp.W, sp.H, sp.NT, sp.NBLK, sp.D
    TOPD = phys.top_draws
    A = arg_types(real, ix.state_ndim)
    outflow, C_OUT = plan.outflow, sp.C_OUT
    windowed = window_row is not None
    reg = register is not None
    # (bound whether used or not: Taichi reads every free variable of a ti.func when it compiles it)
    even, odd, load, store, observed = ((*register.rows, register.load, register.store, register.observed)
                                        if reg else (None, None, None, None, None))
    two = reg and even is not odd                 # even N: one row body per parity

    @ti.func
    def keep_outflow(PR: ti.template(), b, tt, left, right):
        """The row's outflow (left, right) into its partial results, with an outflow observed."""
        if ti.static(outflow):
            PR[ix.ix4(b, tt, 0, C_OUT)] = left
            PR[ix.ix4(b, tt, 0, C_OUT + 1)] = right

    @ti.func
    def one(S: ti.template(), T: ti.template(), PR: ti.template(), PH: ti.template(), PC: ti.template(),
            RS: ti.template(), FW: ti.template(), HC: ti.template(), RC: ti.template(), DX: ti.template(),
            b, r, seed, t0, t1):
        """Rows t0 .. t1 - 1 of realisation r (batch slot b)."""
        calls = ti.i64(0)
        if t0 == 0:
            for blk in range(NBLK):
                phys.top_block(S, b, r, blk, seed)
            calls += TOPD * NBLK
        if ti.static(reg):
            x, xg = load(S, b, t0 % 2)
            for t in range(t0, t1):
                if observed(DX, t, r):
                    store(S, b, t % 2, x, xg)
                    for tl in range(NT):
                        observe_tile(S, PR, PH, PC, RS, FW, HC, DX, b, r, t, t - t0, tl)
                if t < H - 1:
                    left = ti.f64(0.0)
                    right = ti.f64(0.0)
                    if ti.static(two):
                        if t % 2 == 0:
                            x, xg, left, right = even(x, xg, r, t, seed)
                        else:
                            x, xg, left, right = odd(x, xg, r, t, seed)
                    else:
                        x, xg, left, right = even(x, xg, r, t, seed)
                    calls += D * NBLK
                    keep_outflow(PR, b, t - t0, left, right)
            last = ti.min(t1, H - 1)                     # the row x now holds
            store(S, b, last % 2, x, xg)
        else:
            for t in range(t0, t1):
                for tl in range(NT):
                    observe_tile(S, PR, PH, PC, RS, FW, HC, DX, b, r, t, t - t0, tl)
                if t < H - 1:
                    left = ti.f64(0.0)
                    right = ti.f64(0.0)
                    if ti.static(windowed):
                        left, right = window_row(S, b, r, t, seed)
                    else:
                        for blk in range(NBLK):
                            phys.emit_block(S, T, b, r, t, blk, seed)
                        for i in range(W):
                            phys.gather_child(S, T, b, t, i)
                        if ti.static(outflow):
                            left, right = phys.outflow(T, b, t)
                    calls += D * NBLK
                    keep_outflow(PR, b, t - t0, left, right)
        RC[ix.ix2(b, 0)] += calls

    @ti.kernel
    def sweep(S: A.S, T: A.T, PR: A.PR, PH: A.PH, PC: A.PC, RS: A.RS, FW: A.FW, HC: A.HC, RC: A.RC, DX: A.DX,
              nb: ti.i32, r0: ti.i64, seed: ti.u32, t0: ti.i32, t1: ti.i32, spread: ti.i32):
        ti.loop_config(block_dim=grain)
        for q in range(nb * spread):
            if q % spread == 0:
                b = q // spread
                one(S, T, PR, PH, PC, RS, FW, HC, RC, DX, b, r0 + b, seed, t0, t1)

    return sweep
