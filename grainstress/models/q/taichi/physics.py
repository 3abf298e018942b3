"""The q-model row step as ``ti.func``: top row, emission, gathering, outflow.

State: ``S`` at logical index (b, ch, parity, i) holds row t of realisation
b at parity t % 2 (rows are double-buffered); ``T`` at (b, ch, k, p) the
amount parent p of the current row sends down leg k (both stored flat, see
:mod:`.index`).  Channel 0 is the loaded weight w, channel 1
(only with a response) the weightless response g, which shares the q's.

Summation order, as in the NumPy reference: a child starts from w_g (0 for
g) and adds its parents' legs in increasing k; a parent's last leg takes the
remainder (:func:`grainstress.formulae.qsplit.last_leg_amount`).

Section 2.5 effects (:mod:`grainstress.formulae.pile`), compiled only when the
plan has them: the sandpile body (w_g only inside |x| <= c·(t + cap), eq. ``eps``,
geometry in float64), Edwards' bias (q_0 = (1 - v)/2, v = V0·sign(x) + noise·(2u - 1)
with u draw 0 of stream 0, eq. ``epe``) and reflecting walls (after its leg k, an edge
child adds the leg-k amounts that would leave, summed in increasing parent column).  Gathering
(each child pulls its N contributions) keeps that order and is race-free,
and a parent's q is computed once, in :func:`emit_block`, for all its
children.
"""

import types
from functools import lru_cache

import taichi as ti

from grainstress.models.q.plan import STREAM_OVERLOAD, STREAM_Q, QPlan
from grainstress.backends.taichi.draws import lane_draws, make_draws
from grainstress.models.qfamily.taichi import make_fractions
from grainstress.formulae import pile as pile_formulae
from grainstress.formulae.bind import bind_modules
from grainstress.backends.taichi.prims import namespace, observers, physics, real_type
from grainstress.models.q.taichi.spec import Spec


@lru_cache(maxsize=None)
def pile_physics(precision: str):
    """:mod:`grainstress.formulae.pile` as ``ti.func`` in ``precision``."""
    return bind_modules([pile_formulae], {**namespace(precision), "absolute": ti.abs}, wrap=ti.func)


def make_physics(plan: QPlan, sp: Spec, ix) -> types.SimpleNamespace:
    """The row step's ``ti.func`` for ``plan``: ``top_block``, ``emit_block``, ``gather_child``, ``outflow``
    (and ``leg_amounts``, ``q_draws``, ``fractions``, which the register window of :mod:`.window` reuses)."""
    cfg = _constants(plan, sp)
    body, biased = _pile_and_bias(cfg)
    top_block = _top_row(cfg, ix, body)
    leg_amounts, emit_block = _emission(cfg, ix, biased)
    gather_child = _gather(cfg, ix, body)
    outflow = _outflow(cfg, ix)
    return types.SimpleNamespace(top_block=top_block, emit_block=emit_block, gather_child=gather_child,
                                 outflow=outflow, top_draws=cfg.top_draws,
                                 leg_amounts=leg_amounts, q_draws=cfg.q_draws, fractions=cfg.fractions)


def _constants(plan: QPlan, sp: Spec) -> types.SimpleNamespace:
    """The plan's numbers and shapes that the ``ti.func`` read as compile-time constants, the bound
    formulae, and the draws and fractions of its q family."""
    F = physics(plan.precision)
    real = real_type(plan.precision)
    W, N, K, CH = sp.W, sp.N, sp.K, sp.CH
    gw = plan.grain_weight
    periodic = plan.periodic
    ov = plan.overload
    ov_kind = ov.kind
    top_draws = 1 if ov_kind == "random" else 0
    q_draws = make_draws(plan.precision, sp.D, STREAM_Q, plan.rng)
    ov_draws = make_draws(plan.precision, top_draws, STREAM_OVERLOAD, plan.rng)
    fractions = make_fractions(plan.family, plan.precision)
    ragged = W % K != 0                      # the last Philox block is partial
    B0, A0s3, ov_mean, pt_col, pt_mag = ov.terms()
    src = plan.response_source
    one_wrap = W >= N                        # a leg offset wraps at most once
    P, G, O = pile_physics(plan.precision), pile_physics("float64"), observers()
    pile, bias, reflect = bool(plan.pile_c), bool(plan.bias_v0), plan.boundary == "reflecting"
    pile_c, pile_cap, centre = plan.pile_c, plan.pile_cap, plan.pile_center
    v0, noise = plan.bias_v0, plan.bias_noise
    return types.SimpleNamespace(
        F=F, real=real, W=W, N=N, K=K, CH=CH, gw=gw, periodic=periodic, ov_kind=ov_kind, top_draws=top_draws,
        q_draws=q_draws, ov_draws=ov_draws, fractions=fractions, ragged=ragged, B0=B0, A0s3=A0s3,
        ov_mean=ov_mean, pt_col=pt_col, pt_mag=pt_mag, src=src, one_wrap=one_wrap, P=P, G=G, O=O, pile=pile,
        bias=bias, reflect=reflect, pile_c=pile_c, pile_cap=pile_cap, centre=centre, v0=v0, noise=noise)


def _pile_and_bias(cfg):
    """(``body``, ``biased``): the grain weight of a column (the sandpile) and Edwards' biased q_0."""
    real, N, gw, P, G, O = cfg.real, cfg.N, cfg.gw, cfg.P, cfg.G, cfg.O
    pile, pile_c, pile_cap, centre, v0, noise = cfg.pile, cfg.pile_c, cfg.pile_cap, cfg.centre, cfg.v0, cfg.noise

    @ti.func
    def body(i, t):
        """The grain weight of column i of row t: w_g, or w_g inside the pile and 0 outside."""
        w = real(gw)
        if ti.static(pile):
            x = G.pile_x(i, O.row_shift(N, t), ti.f64(centre))
            w = P.pile_body(G.inside_pile(x, ti.f64(pile_c), t, pile_cap), real(gw))
        return w

    @ti.func
    def biased(u, lane: ti.template(), p, t):
        """Edwards' q_0 = (1 - v)/2 of parent p of row t (eq. ``epe``)."""
        x = G.pile_x(p, O.row_shift(N, t), ti.f64(centre))
        v = P.bias_drift(real(v0), ti.cast(G.sign(x), real))
        if ti.static(noise > 0.0):
            v = P.bias_noisy(v, real(noise), u[lane, 0])
        q = ti.Vector.zero(real, 1)
        q[0] = P.bias_fraction(v)
        return q

    return body, biased


def _top_row(cfg, ix, body):
    """``top_block``: row 0 (depth 1) of the columns of one Philox block."""
    real, W, K, CH, ov_kind, ov_draws, ragged = cfg.real, cfg.W, cfg.K, cfg.CH, cfg.ov_kind, cfg.ov_draws, cfg.ragged
    B0, A0s3, ov_mean, pt_col, pt_mag, src = cfg.B0, cfg.A0s3, cfg.ov_mean, cfg.pt_col, cfg.pt_mag, cfg.src

    @ti.func
    def top_column(S: ti.template(), b, i, u, lane: ti.template()):
        w = body(i, 0)
        if ti.static(ov_kind == "uniform"):
            w = w + real(B0)
        if ti.static(ov_kind == "random"):
            w = w + (real(ov_mean) + real(A0s3) * (real(2.0) * u[lane, 0] - real(1.0)))
        if ti.static(ov_kind == "point"):
            if i == pt_col:
                w = w + real(pt_mag)
        S[ix.s(b, 0, 0, i)] = w
        if ti.static(CH == 2):
            S[ix.s(b, 1, 0, i)] = ti.select(i == src, real(1.0), real(0.0))

    @ti.func
    def top_block(S: ti.template(), b, r, blk, seed):
        """Row 0 (depth 1) of columns blk·K..: w = w_g + overload, g = δ(i - source)."""
        u = ov_draws(seed, r, 0, blk)
        for lane in ti.static(range(K)):
            i = blk * K + lane
            if ti.static(ragged):
                if i < W:
                    top_column(S, b, i, u, lane)
            else:
                top_column(S, b, i, u, lane)

    return top_block


def _emission(cfg, ix, biased):
    """(``leg_amounts``, ``emit_block``): a parent's leg amounts, and those of the parents of one block."""
    F, real, W, N = cfg.F, cfg.real, cfg.W, cfg.N
    K, CH, q_draws, fractions = cfg.K, cfg.CH, cfg.q_draws, cfg.fractions
    ragged, bias = cfg.ragged, cfg.bias

    @ti.func
    def leg_amounts(w, q):
        """T_0..T_{N-1} of a parent holding w; the last leg takes the remainder."""
        T = ti.Vector.zero(real, N)
        T[0] = F.leg_amount(q[0], w)
        emitted = T[0]
        for k in ti.static(range(1, N - 1)):
            T[k] = F.leg_amount(q[k], w)
            emitted = emitted + T[k]
        T[N - 1] = F.last_leg_amount(w, emitted)
        return T

    @ti.func
    def emit_parent(S: ti.template(), T: ti.template(), b, par, p, u, lane: ti.template(), t):
        q = fractions(lane_draws(u, lane))
        if ti.static(bias):
            q = biased(u, lane, p, t)
        for ch in ti.static(range(CH)):
            amounts = leg_amounts(S[ix.s(b, ch, par, p)], q)
            for k in ti.static(range(N)):
                T[ix.t(b, ch, k, p)] = amounts[k]

    @ti.func
    def emit_block(S: ti.template(), T: ti.template(), b, r, t, blk, seed):
        """Amounts T_k of the parents blk·K.. of row t: q from one Philox call per draw."""
        par = t % 2
        u = q_draws(seed, r, t, blk)
        for lane in ti.static(range(K)):
            p = blk * K + lane
            if ti.static(ragged):
                if p < W:
                    emit_parent(S, T, b, par, p, u, lane, t)
            else:
                emit_parent(S, T, b, par, p, u, lane, t)

    return leg_amounts, emit_block


def _gather(cfg, ix, body):
    """``gather_child``: child i of row t+1 from its N legs (reflecting walls compiled in)."""
    F, real, W, N, CH, periodic, one_wrap = cfg.F, cfg.real, cfg.W, cfg.N, cfg.CH, cfg.periodic, cfg.one_wrap
    reflect, P = cfg.reflect, cfg.P

    @ti.func
    def gather_child(S: ti.template(), T: ti.template(), b, t, i):
        """Child i of row t+1: w_g, then leg k of parent i - offset(k, t) for k = 0..N-1."""
        dst = 1 - t % 2
        for ch in ti.static(range(CH)):
            acc = real(0.0)
            if ti.static(ch == 0):
                acc = body(i, t + 1)
            for k in ti.static(range(N)):
                p = i - F.leg_offset(k, N, t)
                if ti.static(periodic):
                    if ti.static(one_wrap):
                        p = ti.select(p < 0, p + W, ti.select(p >= W, p - W, p))
                    else:
                        p = p % W
                    acc = acc + T[ix.t(b, ch, k, p)]
                else:
                    if (p >= 0) & (p < W):
                        acc = acc + T[ix.t(b, ch, k, p)]
                    if ti.static(reflect):
                        off = F.leg_offset(k, N, t)
                        if i == W - 1 and off > 0:       # the parents W-off..W-1 would leave right
                            s = real(0.0)                # (0 + a = a: the sum starts from its first term)
                            for pp in range(W - off, W):
                                s = s + T[ix.t(b, ch, k, pp)]
                            acc = P.reflected(acc, s)
                        if i == 0 and off < 0:           # the parents 0..-off-1 would leave left
                            s = real(0.0)
                            for pp in range(-off):
                                s = s + T[ix.t(b, ch, k, pp)]
                            acc = P.reflected(acc, s)
            S[ix.s(b, ch, dst, i)] = acc

    return gather_child


def _outflow(cfg, ix):
    """``outflow``: the weight leaving row t's parents through the sides (float64)."""
    F, W, N = cfg.F, cfg.W, cfg.N

    @ti.func
    def outflow(T: ti.template(), b, t):
        """Weight leaving row t's parents through the left and right sides (float64).

        Per leg, the lost amounts are summed over parents in decreasing p (the
        order of :mod:`.window`), then the legs in increasing k.
        """
        left = ti.f64(0.0)
        right = ti.f64(0.0)
        for k in ti.static(range(N)):
            off = F.leg_offset(k, N, t)
            s = ti.f64(0.0)
            if off > 0:
                for m in range(off):
                    s += ti.f64(T[ix.t(b, 0, k, W - 1 - m)])
                right += s
            elif off < 0:
                for m in range(-off):
                    s += ti.f64(T[ix.t(b, 0, k, -off - 1 - m)])
                left += s
        return left, right

    return outflow
