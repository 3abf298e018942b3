"""One row of one realisation in a single pass, the children's sums held in registers.

Used by the sweep design (:mod:`.sweep`) when the plan allows it
(:func:`usable`); it replaces :func:`~.physics.emit_block` +
:func:`~.physics.gather_child` and gives the same bits, without the leg
amounts ever going to memory.

Parents are visited in decreasing column p.  Child c takes leg k from
parent c - offset(k, t), so, visiting parents downwards, a child receives
its legs in increasing k: exactly the reference's order (w_g, then T_0,
T_1, ...).  ``acc[ch, j]`` holds the partial sum of child p + offset(0, t) + j;
parent p adds its leg j to it, child p + offset(N-1, t) is then complete
and stored, and the window shifts by one column.

Periodic sides: the parents 0..N-2 are first visited as the wrapped
columns W..W+N-2 (a warm-up that stores nothing), so that the children
stored first are complete; the Philox uniforms of their blocks are kept
and reused when the sweep reaches them again, so every block still costs
one Philox call per draw.  Open sides: legs that leave the silo are added
to the outflow (per leg, in decreasing p, as :func:`~.physics.outflow`).

Code size: the full blocks have their K lanes unrolled; the warm-up and a
partial last block are visited one parent at a time, so the step is inlined
at most 3K + 1 times whatever W (JIT compile a few seconds for N <= 8).
"""
import types

import taichi as ti

from grainstress.models.q.plan import QPlan
from grainstress.backends.taichi.draws import lane_draws
from grainstress.backends.taichi.prims import physics, real_type
from grainstress.models.q.taichi.spec import Spec

MAX_LEGS = 8  # wider windows spill registers; the two-pass emit/gather is used instead


def usable(plan: QPlan, sp: Spec) -> bool:
    """The window needs W >= 2N (one wrap at most) and, periodic, the warm-up blocks apart
    from the last block."""
    nwb = -(-(sp.N - 1) // sp.K)
    if sp.N > MAX_LEGS or sp.W < 2 * sp.N:
        return False
    if plan.boundary == "reflecting" or plan.pile_c or plan.bias_v0:
        return False   # section 2.5 effects: the two-pass emit/gather of physics.py implements them
    return not plan.periodic or sp.NBLK - 1 >= nwb


def make_window(plan: QPlan, sp: Spec, ix, phys):
    """``ti.func row(S, b, r, t, seed) -> (left, right)``: row t+1 from row t in one pass (see the module doc)."""
    cfg = _window_constants(plan, sp, phys)
    return _row(cfg, ix, _step(cfg, ix))


def _window_constants(plan: QPlan, sp: Spec, phys) -> types.SimpleNamespace:
    """The window's compile-time constants: the visiting order of the parents (warm-up, partial last block,
    full blocks) and the q pieces of :func:`.physics.make_physics` that it reuses."""
    F = physics(plan.precision)
    real = real_type(plan.precision)
    W, N, K, CH, D = sp.W, sp.N, sp.K, sp.CH, sp.D
    DW = max(D, 1)
    periodic, outflow = plan.periodic, plan.outflow
    gw = plan.grain_weight
    NWB = -(-(N - 1) // K) if periodic else 0    # blocks of the warm-up parents 0..N-2
    V0 = W + N - 2 if periodic else W - 1        # first (virtual) parent column visited
    full_last = W % K == 0
    V1 = W if full_last else (sp.NBLK - 1) * K   # step 1 visits the columns V0 .. V1
    BTOP = sp.NBLK - 1 if full_last else sp.NBLK - 2   # step 2: blocks BTOP .. NWB
    NFULL = BTOP + 1 - NWB
    PAIR = 2 if N == 2 else 1                    # full blocks per iteration of step 2
    leg_amounts, q_draws, fractions = phys.leg_amounts, phys.q_draws, phys.fractions
    return types.SimpleNamespace(
        F=F, real=real, W=W, N=N, K=K, CH=CH, DW=DW, periodic=periodic, outflow=outflow, gw=gw, NWB=NWB,
        V0=V0, V1=V1, BTOP=BTOP, NFULL=NFULL, PAIR=PAIR, leg_amounts=leg_amounts, q_draws=q_draws,
        fractions=fractions)


def _step(cfg, ix):
    """``step``: parent p adds its legs to the window; the child they complete is stored."""
    F, real, W, N = cfg.F, cfg.real, cfg.W, cfg.N
    CH, periodic, outflow, gw = cfg.CH, cfg.periodic, cfg.outflow, cfg.gw
    leg_amounts = cfg.leg_amounts

    @ti.func
    def step(S: ti.template(), b, par, dst, p, v, q, acc, lost, t, off_last):
        """Parent p (visited as column v) adds its legs; child p + offset(N-1) is then done."""
        for ch in ti.static(range(CH)):
            T = leg_amounts(S[ix.s(b, ch, par, p)], q)
            for j in ti.static(range(N)):
                acc[ch, j] = acc[ch, j] + T[j]
            if v < W:                                    # not a warm-up visit
                c = p + off_last
                if ti.static(periodic):
                    c = ti.select(c >= W, c - W, c)
                    S[ix.s(b, ch, dst, c)] = acc[ch, N - 1]
                else:
                    if c < W:
                        S[ix.s(b, ch, dst, c)] = acc[ch, N - 1]
                if ti.static(outflow and ch == 0):
                    for k in ti.static(range(N)):
                        ck = p + F.leg_offset(k, N, t)
                        if ck < 0:
                            lost[0, k] += ti.f64(T[k])
                        elif ck >= W:
                            lost[1, k] += ti.f64(T[k])
            for j in ti.static(range(N - 1, 0, -1)):
                acc[ch, j] = acc[ch, j - 1]
            acc[ch, 0] = real(0.0)
            if ti.static(ch == 0):
                acc[ch, 0] = real(gw)
        return acc, lost

    return step


def _row(cfg, ix, step):
    """``row``: the parents of a row visited in decreasing column, in the three steps of the module doc."""
    F, real, W, N, K, CH, DW, gw = cfg.F, cfg.real, cfg.W, cfg.N, cfg.K, cfg.CH, cfg.DW, cfg.gw
    periodic, outflow, q_draws, fractions = cfg.periodic, cfg.outflow, cfg.q_draws, cfg.fractions
    NWB, V0, V1, BTOP, NFULL, PAIR = cfg.NWB, cfg.V0, cfg.V1, cfg.BTOP, cfg.NFULL, cfg.PAIR

    @ti.func
    def row(S: ti.template(), b, r, t, seed):
        """Row t+1 from row t; returns the outflow (left, right) in float64."""
        par = t % 2
        dst = 1 - par
        off_first = F.leg_offset(0, N, t)
        off_last = F.leg_offset(N - 1, N, t)
        acc = ti.Matrix.zero(real, CH, N)
        for j in ti.static(range(N)):
            acc[0, j] = real(gw)
        lost = ti.Matrix.zero(ti.f64, 2, N)
        kept = ti.Matrix.zero(real, max(NWB, 1) * K, DW)
        u = ti.Matrix.zero(real, K, DW)
        # 1. the warm-up (periodic) and a partial last block: one parent at a time
        for n in range(V0 + 1 - V1):
            v = V0 - n
            p = v
            if ti.static(periodic):
                if v >= W:
                    p = v - W
            blk = p // K
            lane = p - blk * K
            if lane == K - 1 or v == V0 or v == W - 1:   # entering a block
                u = q_draws(seed, r, t, blk)
                if ti.static(periodic):
                    if v >= W:                           # a warm-up block: keep its uniforms
                        for ln in ti.static(range(K)):
                            for d in ti.static(range(DW)):
                                kept[blk * K + ln, d] = u[ln, d]
            acc, lost = step(S, b, par, dst, p, v, fractions(lane_draws(u, lane)), acc, lost, t, off_last)
        # 2. the full blocks down to NWB: one Philox call per draw, lanes unrolled.  For N = 2
        #    the blocks go in pairs, so that two independent Philox chains (latency-bound
        #    rounds) overlap: +5% site-updates/s on the narrow benchmark, K more inlined steps.
        for n in range(NFULL // PAIR):
            blk = BTOP - PAIR * n
            u = q_draws(seed, r, t, blk)
            u2 = u
            if ti.static(PAIR == 2):
                u2 = q_draws(seed, r, t, blk - 1)
            for lane in ti.static(range(K - 1, -1, -1)):
                p = blk * K + lane
                acc, lost = step(S, b, par, dst, p, p, fractions(lane_draws(u, lane)), acc, lost, t, off_last)
            if ti.static(PAIR == 2):
                for lane in ti.static(range(K - 1, -1, -1)):
                    p = (blk - 1) * K + lane
                    acc, lost = step(S, b, par, dst, p, p, fractions(lane_draws(u2, lane)), acc, lost, t,
                                     off_last)
        if ti.static(NFULL % PAIR == 1):
            u = q_draws(seed, r, t, NWB)
            for lane in ti.static(range(K - 1, -1, -1)):
                p = NWB * K + lane
                acc, lost = step(S, b, par, dst, p, p, fractions(lane_draws(u, lane)), acc, lost, t, off_last)
        # 3. periodic: the warm-up blocks again, from the kept uniforms, lanes unrolled
        if ti.static(periodic):
            for n in range(NWB):
                blk = NWB - 1 - n
                for ln in ti.static(range(K)):
                    for d in ti.static(range(DW)):
                        u[ln, d] = kept[blk * K + ln, d]
                for lane in ti.static(range(K - 1, -1, -1)):
                    p = blk * K + lane
                    acc, lost = step(S, b, par, dst, p, p, fractions(lane_draws(u, lane)), acc, lost, t, off_last)
        else:
            for j in ti.static(range(1, N)):             # children left with no parent below
                c = off_first - 1 + j
                if c >= 0:
                    for ch in ti.static(range(CH)):
                        S[ix.s(b, ch, dst, c)] = acc[ch, j]
        return side_sums(lost, N, outflow)

    return row


@ti.func
def side_sums(lost, N: ti.template(), outflow: ti.template()):
    """(left, right): the float64 outflow of a row from its per-leg sums ``lost[side, k]``, the legs in
    increasing k (0, 0 without an outflow)."""
    left = ti.f64(0.0)
    right = ti.f64(0.0)
    if ti.static(outflow):
        for k in ti.static(range(N)):
            left += lost[0, k]
            right += lost[1, k]
    return left, right
