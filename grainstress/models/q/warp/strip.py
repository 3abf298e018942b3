"""Emission of one row: every parent splits its weight once, every child sums its legs.

Child j of row t+1 receives leg k from parent j - offset(k, t)
(:func:`lattice.leg_offset`); offsets grow with k, so with
P(j) = j - offset(0, t) the parents of child j are P, P-1, ..., P-N+1.
Parents are visited in increasing column order, in blocks of K (one Philox
call per block and draw), and the amounts T_k of the last N parents are
kept in a small ring R (R[m] = T of parent P - m); child j is complete when
parent P(j) arrives and is

    w_child = w_g + R[0,0] + R[1,1] + ... + R[N-1,N-1],

summed in increasing k exactly as ``emit`` of the NumPy reference does.
Each parent's q is computed once and serves the loaded channel w, the
response channel g and the outflow.

Parents are read from memory a tile of :data:`TILE` = 8 ahead of their use,
so that each thread has 8 loads in flight while it runs Philox.

* :func:`whole_row` (``SWEEP``): one thread emits a whole row.  Periodic
  sides: the ring after parent min(N-2, W-1) is saved, and the N-1 children
  that wrap are completed at the end from it, so no parent is computed twice.
* :func:`strip` (``ROWS``): one thread emits children [j0, j1); it also visits
  the N-1 parents just beyond its strip (a halo, whose q the neighbouring
  thread computes too; with periodic sides the halo of the end strips wraps).
  Missing parents beyond open sides contribute 0 (w + 0 = w).
"""

import types
from functools import lru_cache

import warp as wp

from grainstress.models.qfamily import warp as family
from grainstress.models.q.warp import features
from grainstress.backends.warp import philox
from grainstress.models.q.warp import site
from grainstress.backends.warp.prims import C3, F, F3, F4, REAL
from grainstress.models.q.warp.spec import PARAMS, Spec


def _ring(spec: Spec):
    real, N = REAL[spec.precision], spec.legs
    RM = wp.types.matrix(shape=(N, N), dtype=real)
    TV = wp.types.vector(length=N, dtype=real)

    @wp.func
    def push(R: RM, T: TV):
        # whole rows move: a saved ring (periodic whole_row) needs every leg of its parents;
        # elsewhere the compiler drops the entries k < m, which are never read
        for m in range(wp.static(N - 1), 0, -1):
            for k in range(wp.static(N)):
                R[m, k] = R[m - 1, k]
        for k in range(wp.static(N)):
            R[0, k] = T[k]
        return R

    @wp.func
    def gather(R: RM, body: real):
        v = body
        for k in range(wp.static(N)):
            v = v + R[k, k]
        return v

    return RM, TV, push, gather


TILE = 8   # parents read ahead at once (a multiple of both K = 4 and K = 2)


@wp.func
def fmod(a: int, m: int):
    """a mod m in [0, m) for any sign of a (Warp's % truncates, its // floors)."""
    return ((a % m) + m) % m


@lru_cache(maxsize=None)
def parent_pieces(spec: Spec) -> types.SimpleNamespace:
    """What every emission scheme (``whole_row``, ``strip``, REG, TILE) splits a parent with: the ring
    (``RM``, ``TV``, ``push``, ``gather``), the block's Philox words (``load_words``, ``WM``), the fractions
    and amounts (``q_of``, ``split``) and the outflow counter (``lost``)."""
    D = spec.draws
    RM, TV, push, gather = _ring(spec)
    return types.SimpleNamespace(RM=RM, TV=TV, push=push, gather=gather, load_words=philox.loader(D, spec.rng),
                                 WM=philox.words_type(D), q_of=family.fractions(spec.family, spec.precision, D, 0, PARAMS[spec.precision]),
                                 split=family.amounts(spec.legs, spec.precision), lost=site.outflow(spec))


@lru_cache(maxsize=None)
def row_emitters(spec: Spec):
    """``(whole_row, strip)``: the two emission functions of ``spec`` (see the module doc)."""
    e = _emission(spec)
    tile = _tile_reader(spec, e)
    child = _child(spec, e)
    return _whole_row(spec, e, tile, child), _strip(spec, e, tile, child)


def _emission(spec: Spec) -> types.SimpleNamespace:
    """What both emission functions use: the parent pieces, the state layout and the site observer, the
    section 2.5 effects compiled into ``spec``, and the tiling of the parents."""
    real, N, W, K, D = REAL[spec.precision], spec.legs, spec.width, spec.K, spec.draws
    NBLK, periodic, resp, outf = spec.nblk, spec.periodic, spec.response, spec.outflow
    Fp = F[spec.precision]
    Params = PARAMS[spec.precision]
    AV = site.acc_type(spec)
    pc = parent_pieces(spec)
    RM, TV, push, gather, load_words, WM = pc.RM, pc.TV, pc.push, pc.gather, pc.load_words, pc.WM
    q_of, split, lost = pc.q_of, pc.split, pc.lost
    load, store = site.layout(spec)
    observe = site.observer(spec)
    # section 2.5 effects (features.py): compiled only where the spec has them
    pile, bias, reflect = bool(spec.pile), bool(spec.bias), spec.reflect
    body_of = features.body(spec) if pile else None
    q_bias = features.biased(spec) if bias else None
    wall_gather = features.walls(spec, RM) if reflect else None
    G = features.G   # float64 geometry
    PS = min(N - 2, W - 1)          # the parent after which the periodic ring is saved
    U = max(1, TILE // K)           # Philox blocks per tile
    TK = U * K
    TileV = wp.types.vector(length=TK, dtype=real)
    A3 = wp.array3d(dtype=real)
    return types.SimpleNamespace(real=real, Fp=Fp, Params=Params, AV=AV, RM=RM, TV=TV, push=push, gather=gather,
                                 load_words=load_words, WM=WM, q_of=q_of, split=split, lost=lost, load=load,
                                 store=store, observe=observe, pile=pile, bias=bias, reflect=reflect,
                                 body_of=body_of, q_bias=q_bias, wall_gather=wall_gather, G=G, PS=PS, U=U, TK=TK,
                                 TileV=TileV, A3=A3)


def _tile_reader(spec: Spec, e):
    """``tile(w, par, P0, p_lo, p_hi, b)``: the parents P0 .. P0 + TK - 1 of a row (those in [p_lo, p_hi])."""
    W, periodic, load, TK, TileV, A3 = spec.width, spec.periodic, e.load, e.TK, e.TileV, e.A3

    # Parents are read a tile ahead: the loads of tile n+1 are issued before the
    # children of tile n are stored (the two parities share one array, so the
    # compiler may not move a load above a store by itself).
    @wp.func
    def tile(w: A3, par: int, P0: int, p_lo: int, p_hi: int, b: int):
        v = TileV()
        for i in range(wp.static(TK)):
            P = P0 + i
            if P >= p_lo and P <= p_hi:
                if wp.static(periodic):
                    v[i] = load(w, par, fmod(P, W), b)
                else:
                    if P >= 0 and P < W:
                        v[i] = load(w, par, P, b)
        return v

    return tile


def _child(spec: Spec, e):
    """``child(R, Rg, j, body, acc, ...)``: child j complete, stored and observed (walls, pile compiled in)."""
    real, Params, AV, RM, gather, store, observe = e.real, e.Params, e.AV, e.RM, e.gather, e.store, e.observe
    pile, reflect, body_of, wall_gather, resp, A3 = e.pile, e.reflect, e.body_of, e.wall_gather, spec.response, e.A3

    @wp.func
    def child(R: RM, Rg: RM, j: int, body: real, acc: AV, w: A3, g: A3, dst: int, b: int, tc: int,
              mu: wp.float64, xs: wp.float64, hd: int, rd: int, nf: int, prm: Params,
              counts: C3, rbuf: F3, fbuf: F4):
        if wp.static(pile or reflect):   # (a plain spec compiles the else branch only, as before)
            bw = body
            if wp.static(pile):
                bw = wp.static(body_of)(j, xs, tc, body)
            if wp.static(reflect):
                cw = wp.static(wall_gather)(R, bw, j, tc - 1)
            else:
                cw = gather(R, bw)
        else:
            cw = gather(R, body)
        store(w, dst, j, b, cw)
        cg = real(0.0)
        if wp.static(resp):
            if wp.static(reflect):
                cg = wp.static(wall_gather)(Rg, real(0.0), j, tc - 1)
            else:
                cg = gather(Rg, real(0.0))
            store(g, dst, j, b, cg)
        return observe(acc, cw, cg, j, b, tc, mu, xs, hd, rd, nf, prm, counts, rbuf, fbuf)

    return child


def _whole_row(spec: Spec, e, tile, child):
    """``whole_row`` (SWEEP): one thread emits a whole row (see the module doc)."""
    N, W, K, D, NBLK = spec.legs, spec.width, spec.K, spec.draws, spec.nblk
    periodic, resp, outf = spec.periodic, spec.response, spec.outflow
    Fp, Params, AV, RM, TV, push, load_words, WM = e.Fp, e.Params, e.AV, e.RM, e.TV, e.push, e.load_words, e.WM
    q_of, split, lost, bias, q_bias, G, PS, U, TK = e.q_of, e.split, e.lost, e.bias, e.q_bias, e.G, e.PS, e.U, e.TK
    TileV, A3 = e.TileV, e.A3

    @wp.func
    def whole_row(w: A3, g: A3, b: int, r: wp.uint32, t: int, n_tiles: int, mu: wp.float64, xs: wp.float64,
                  hd: int, rd: int, nf: int, prm: Params, counts: C3, rbuf: F3, fbuf: F4):
        par = t % 2
        dst = 1 - par
        off0 = Fp.leg_offset(0, N, t)
        body = prm.wg
        acc = AV()
        R = RM()
        Rg = RM()
        S = RM()
        Sg = RM()
        m = WM()
        calls = int(0)
        nw = tile(w, par, 0, 0, W - 1, b)
        ng = TileV()
        if wp.static(resp):
            ng = tile(g, par, 0, 0, W - 1, b)
        # n_tiles (= NT) arrives as an argument: a loop over a constant range that holds
        # wp.static expressions is always unrolled by Warp, and NT unrolled tiles would
        # make the compile time grow with the width
        for tl in range(n_tiles):
            cw = nw
            cg = ng
            if tl + 1 < n_tiles:
                nw = tile(w, par, (tl + 1) * TK, 0, W - 1, b)
                if wp.static(resp):
                    ng = tile(g, par, (tl + 1) * TK, 0, W - 1, b)
            for u in range(wp.static(U)):
                c = tl * U + u
                if c < NBLK:
                    if wp.static(D > 0):
                        m = load_words(prm.seed, r, c, t, 0)
                        calls += D
                    for s in range(wp.static(K)):
                        p = c * K + s
                        if p < W:
                            q = q_of(m, s, prm)
                            if wp.static(bias):
                                q = wp.static(q_bias)(m, s, p, G.parent_shift(xs))
                            T = split(q, cw[wp.static(u * K + s)])
                            R = push(R, T)
                            if wp.static(resp):
                                Rg = push(Rg, split(q, cg[wp.static(u * K + s)]))
                            if wp.static(outf):
                                acc = lost(acc, T, p, t, True, True)
                            if wp.static(periodic):
                                if p == PS:
                                    S = R
                                    Sg = Rg
                                if p >= N - 1:
                                    acc = child(R, Rg, (p + off0) % W, body, acc, w, g, dst, b, t + 1,
                                                mu, xs, hd, rd, nf, prm, counts, rbuf, fbuf)
                            else:
                                if p + off0 >= 0:
                                    acc = child(R, Rg, p + off0, body, acc, w, g, dst, b, t + 1,
                                                mu, xs, hd, rd, nf, prm, counts, rbuf, fbuf)
        # the N-1 virtual parents W..W+N-2: parents 0..N-2 again (periodic) or missing (open)
        for i in range(wp.static(N - 1)):
            T = TV()
            Tg = TV()
            if wp.static(periodic):
                T = S[PS - i % W]
                Tg = Sg[PS - i % W]
            R = push(R, T)
            if wp.static(resp):
                Rg = push(Rg, Tg)
            P = W + i
            if wp.static(periodic):
                if P >= N - 1:
                    acc = child(R, Rg, (P + off0) % W, body, acc, w, g, dst, b, t + 1,
                                mu, xs, hd, rd, nf, prm, counts, rbuf, fbuf)
            else:
                if P + off0 < W:
                    acc = child(R, Rg, P + off0, body, acc, w, g, dst, b, t + 1,
                                mu, xs, hd, rd, nf, prm, counts, rbuf, fbuf)
        return acc, calls

    return whole_row


def _strip(spec: Spec, e, tile, child):
    """``strip`` (ROWS): one thread emits children [j0, j1) and visits the N-1 halo parents beyond them."""
    N, W, K, D, NBLK = spec.legs, spec.width, spec.K, spec.draws, spec.nblk
    periodic, resp, outf = spec.periodic, spec.response, spec.outflow
    Fp, Params, AV, RM, TV, push, load_words, WM = e.Fp, e.Params, e.AV, e.RM, e.TV, e.push, e.load_words, e.WM
    q_of, split, lost, bias, q_bias, G, U = e.q_of, e.split, e.lost, e.bias, e.q_bias, e.G, e.U
    TileV, A3 = e.TileV, e.A3

    @wp.func
    def strip(w: A3, g: A3, b: int, r: wp.uint32, t: int, j0: int, j1: int, mu: wp.float64,
              xs: wp.float64, hd: int, rd: int, nf: int, prm: Params, counts: C3, rbuf: F3, fbuf: F4):
        par = t % 2
        dst = 1 - par
        off0 = Fp.leg_offset(0, N, t)
        body = prm.wg
        acc = AV()
        R = RM()
        Rg = RM()
        m = WM()
        calls = int(0)
        p_lo = j0 - off0 - (N - 1)
        p_hi = j1 - 1 - off0
        c_lo = (p_lo - fmod(p_lo, K)) // K
        c_hi = (p_hi - fmod(p_hi, K)) // K
        n_tiles = (c_hi - c_lo + U) // U
        nw = tile(w, par, c_lo * K, p_lo, p_hi, b)
        ng = TileV()
        if wp.static(resp):
            ng = tile(g, par, c_lo * K, p_lo, p_hi, b)
        for tl in range(n_tiles):
            cw = nw
            cg = ng
            if tl + 1 < n_tiles:
                nw = tile(w, par, (c_lo + (tl + 1) * U) * K, p_lo, p_hi, b)
                if wp.static(resp):
                    ng = tile(g, par, (c_lo + (tl + 1) * U) * K, p_lo, p_hi, b)
            for u in range(wp.static(U)):
                cv = c_lo + tl * U + u
                if cv <= c_hi:
                    if wp.static(D > 0):
                        if wp.static(periodic and W % K == 0):
                            m = load_words(prm.seed, r, fmod(cv, NBLK), t, 0)
                            calls += D
                        else:
                            if cv >= 0 and cv < NBLK:
                                m = load_words(prm.seed, r, cv, t, 0)
                                calls += D
                    for s in range(wp.static(K)):
                        P = cv * K + s
                        if P >= p_lo and P <= p_hi:
                            T = TV()
                            Tg = TV()
                            inside = P >= 0 and P < W
                            if wp.static(periodic) or inside:
                                p = P
                                if wp.static(periodic):
                                    p = fmod(P, W)
                                q = q_of(m, s, prm)
                                if wp.static(bias):
                                    q = wp.static(q_bias)(m, s, p, G.parent_shift(xs))
                                if wp.static(periodic and W % K != 0 and D > 0):
                                    if not inside:
                                        # a wrapped block that straddles two Philox blocks
                                        m2 = load_words(prm.seed, r, p // K, t, 0)
                                        calls += D
                                        q = q_of(m2, p % K, prm)
                                        if wp.static(bias):
                                            q = wp.static(q_bias)(m2, p % K, p, G.parent_shift(xs))
                                T = split(q, cw[wp.static(u * K + s)])
                                if wp.static(resp):
                                    Tg = split(q, cg[wp.static(u * K + s)])
                                if wp.static(outf):
                                    acc = lost(acc, T, p, t, j0 == 0, j1 == W)
                            R = push(R, T)
                            if wp.static(resp):
                                Rg = push(Rg, Tg)
                            if P >= p_lo + N - 1:
                                acc = child(R, Rg, P + off0, body, acc, w, g, dst, b, t + 1,
                                            mu, xs, hd, rd, nf, prm, counts, rbuf, fbuf)
        return acc, calls

    return strip
