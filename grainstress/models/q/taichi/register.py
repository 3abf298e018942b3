"""Design ``reg``: the sweep with each row held in registers (narrow silos, eq. ``liudiscret``).

One thread per realisation, as in the sweep (:mod:`.sweep`), but the W
columns of w (and of the response g) are a local ``ti.Vector`` whose every
index is a compile-time constant: the parents, the Philox blocks and the
children are unrolled with ``ti.static``, so the compiler keeps the row in
registers and a row costs no memory traffic.  The state is read from the
sweep's buffers at the start of a chunk of rows and written back at its end;
rows that an observer reads are stored first, so the observers, the partial
results and the reductions are the sweep's.  This is Warp's ``REG`` scheme
(``models/q/warp/register.py``) in Taichi.

Arithmetic, in the order of :func:`.physics.gather_child` (and so of the
NumPy reference), site by site: child c of row t+1 starts from w_g (0 for
g) and adds leg k of parent c - offset(k, t) for k = 0..N-1 (parents outside
open sides skipped); a parent's legs are :func:`.physics.leg_amounts`; its q
comes from one Philox call per draw per block of K parents (the counters of
:mod:`grainstress.backends.taichi.draws`).  The outflow sums, per leg, the
amounts leaving in decreasing parent column, then the legs in increasing k,
as :func:`.physics.outflow`.  The emission schedule (which children a parent
completes) is worked out here in Python, so the unrolled code writes each
child as soon as its last parent is split and no leg amount stays live
longer than it must.

The leg offsets depend on the parity of t for even N (figure ``liufig``), so
even N compiles one body per parity; odd N has one.

Never chosen by ``auto`` (:meth:`.kernel.QKernel.design_for`): it did not beat the sweep on a GPU and
compiles several times longer on a CPU (``benchmarks/RESULTS.md``); ``GRAINSTRESS_TAICHI_DESIGN = reg``
selects it.
"""

import taichi as ti

from grainstress.backends.taichi.draws import lane_draws
from grainstress.backends.taichi.prims import real_type
from grainstress.formulae import lattice
from grainstress.models.q.plan import QPlan
from grainstress.models.q.taichi import window
from grainstress.models.q.taichi.spec import Spec
from grainstress.backends.contract import MAX_FIELDS, REGISTER_ROW_VALUES

# Widest row kept in registers, in values of state per thread (W, or 2W with a response), per precision:
# the bound of Warp's REG too (backends.contract.REGISTER_ROW_VALUES)
MAX_STATE = REGISTER_ROW_VALUES
# Most legs: every parent's q and legs are unrolled, and Taichi's compile time grows faster than the code
# (on this 2-core machine, W = 21, N = 5 with a response: 85 s against 14 s for the sweep)
MAX_LEGS = 4


def usable(plan: QPlan, sp: Spec) -> bool:
    """The register design applies: the register window's envelope (:func:`.window.usable`: no section 2.5
    effect, W >= 2N), at most ``MAX_LEGS`` legs and a row of at most ``MAX_STATE`` values."""
    return (window.usable(plan, sp) and sp.N <= MAX_LEGS
            and sp.W * sp.CH <= MAX_STATE[plan.precision])


def schedule(W: int, N: int, parity: int, periodic: bool) -> tuple:
    """The emission order of one row of the given parity: ``((p, children), ...)`` over the parents p in
    decreasing column, where ``children`` are the ``(c, legs)`` that parent p completes, ``legs`` the
    ``(parent, k)`` of child c in increasing k.  Children with a parent both at the right and at the left
    end of a periodic row are completed after the last parent (p = 0)."""
    offs = [lattice.leg_offset(k, N, parity) for k in range(N)]
    legs = {}
    for c in range(W):
        ls = []
        for k in range(N):
            p = c - offs[k]
            if periodic:
                ls.append((p % W, k))
            elif 0 <= p < W:
                ls.append((p, k))
        legs[c] = tuple(ls)
    done, out = set(), []
    for p in range(W - 1, -1, -1):
        ready = tuple((c, legs[c]) for c in range(W)
                      if c not in done and legs[c] and all(q >= p for q, _ in legs[c]))
        done.update(c for c, _ in ready)
        out.append((p, ready))
    assert len(done) == sum(1 for c in range(W) if legs[c]), "every child with a parent is completed"
    return tuple(out)


def make_register(plan: QPlan, sp: Spec, phys):
    """``(even, odd)``: ``ti.func row(x, xg, r, t, seed) -> (x, xg, left, right)`` for rows t of even and of
    odd t (the same function for odd N): rows t+1 of w and g (``(W,)`` vectors; xg only with a response,
    else a placeholder) from rows t, and the float64 outflow through the left and right sides (0 with
    periodic sides)."""
    real = real_type(plan.precision)
    W, N, K, CH = sp.W, sp.N, sp.K, sp.CH
    outflow = plan.outflow
    gw = plan.grain_weight
    leg_amounts, q_draws, fractions = phys.leg_amounts, phys.q_draws, phys.fractions
    parities = (0, 1) if N % 2 == 0 else (0,)
    plans = [schedule(W, N, par, plan.periodic) for par in parities]
    GW = W if CH == 2 else 1                      # rows of the response's leg amounts (1: a placeholder)
    offsets = [tuple(lattice.leg_offset(k, N, par) for k in range(N)) for par in parities]

    def body_for(order, offs):
        @ti.func
        def body(x, xg, r, t, seed):
            # children are written into x in place: child c is completed after its lowest parent
            # c - offset(N-1, t) <= c, and parents are visited in decreasing column, so every parent
            # at or above c has been split already (the wrapped children come after parent 0)
            Tm = ti.Matrix.zero(real, W, N)
            Tg = ti.Matrix.zero(real, GW, N)
            lost = ti.Matrix.zero(ti.f64, 2, N)
            u = q_draws(seed, r, t, (W - 1) // K)
            for p, children in ti.static(order):
                if ti.static(p % K == K - 1 and p != W - 1):     # entering a new (full) block
                    u = q_draws(seed, r, t, p // K)
                q = fractions(lane_draws(u, p % K))
                T = leg_amounts(x[p], q)
                for k in ti.static(range(N)):
                    Tm[p, k] = T[k]
                if ti.static(CH == 2):
                    G = leg_amounts(xg[p], q)
                    for k in ti.static(range(N)):
                        Tg[p, k] = G[k]
                if ti.static(outflow):
                    for k in ti.static(range(N)):
                        if ti.static(p + offs[k] < 0):
                            lost[0, k] += ti.f64(T[k])
                        if ti.static(p + offs[k] >= W):
                            lost[1, k] += ti.f64(T[k])
                for c, legs in ti.static(children):
                    s = real(gw)
                    for pk, k in ti.static(legs):
                        s = s + Tm[pk, k]
                    x[c] = s
                    if ti.static(CH == 2):
                        sg = real(0.0)
                        for pk, k in ti.static(legs):
                            sg = sg + Tg[pk, k]
                        xg[c] = sg
            left, right = window.side_sums(lost, N, outflow)
            return x, xg, left, right

        return body

    bodies = tuple(body_for(o, offs) for o, offs in zip(plans, offsets))
    return bodies[0], bodies[-1]


def make_row_io(plan: QPlan, sp: Spec, ix):
    """``(load(S, b, par) -> (x, xg), store(S, b, par, x, xg), observed(DX, t, r) -> bool)``: a row of
    the state buffer in and out of registers, and whether an observer reads row t of realisation r."""
    real = real_type(plan.precision)
    W, CH = sp.W, sp.CH
    GW = W if CH == 2 else 1                      # the response row (1: a placeholder)
    every_row = plan.profile or plan.response
    slots = [j for j, used in enumerate((sp.hist_slots, sp.corr_slots, sp.resp_slots, sp.pres_slots)) if used]
    fields = plan.fields
    HIT = 1 if every_row else 0

    @ti.func
    def load(S: ti.template(), b, par):
        x = ti.Vector.zero(real, W)
        xg = ti.Vector.zero(real, GW)
        for i in ti.static(range(W)):
            x[i] = S[ix.s(b, 0, par, i)]
            if ti.static(CH == 2):
                xg[i] = S[ix.s(b, 1, par, i)]
        return x, xg

    @ti.func
    def store(S: ti.template(), b, par, x, xg):
        for i in ti.static(range(W)):
            S[ix.s(b, 0, par, i)] = x[i]
            if ti.static(CH == 2):
                S[ix.s(b, 1, par, i)] = xg[i]

    @ti.func
    def observed(DX: ti.template(), t, r) -> ti.i32:
        hit = ti.i32(HIT)
        if ti.static(not every_row):
            for j in ti.static(slots):
                if DX[t, j] >= 0:
                    hit = 1
            if ti.static(fields):
                if r < MAX_FIELDS:
                    hit = 1
        return hit

    return load, store, observed


__all__ = ["MAX_LEGS", "MAX_STATE", "make_register", "make_row_io", "schedule", "usable"]
