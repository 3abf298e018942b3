"""Emission of one row of the tensorial models (eqs. ``equiF1bis``/``equiF2bis``, ``wemicro1/2``).

A thread owning children [j0, j1) of row t+1 visits the parents j0-1..j1 of
row t in increasing column order (one halo parent each side: with periodic
sides they wrap and are recomputed, except parent 0 as the right halo of a
thread that already emitted it, whose T(-1) legs are kept; with open sides
they are absent and contribute 0, as the zero column of the NumPy
reference).  Each parent's coefficients are computed once
(:mod:`grainstress.models.tensorial.formulae.noise`, the parent's own) and serve both
components and both channels; its legs T(+1), T(0), T(-1)
(:mod:`grainstress.models.tensorial.formulae.emission`) are kept in a ring of two parents,
and child j is summed when parent j+1 arrives, in the reference's order
body + T(+1) of j-1 + T(0) of j + T(-1) of j+1.  With a no-tension rule
(``spec.no_tension``) a parent's legs of both channels pass through
:func:`.tension.tension_rule` before they are summed or leave as outflow.

Random numbers: the Philox words of one block of K virtual columns (K = 4
float32, 2 float64) are loaded once and kept while consecutive parents stay
in the block: the coefficient noise of grain (t, i) is word (i // ℓ_x) % K of
the call (i // ℓ_x // K, t // ℓ_t, draw, ``STREAM_COEF``); the three-leg p is
word i % K of (i // K, t, 0, ``STREAM_P``) (:mod:`grainstress.models.tensorial.plan`).  A band noise's
M phases are the same for the whole row: loaded once per row and thread, before the first parent
(:mod:`.band`), into rows of the same words matrix that the block reloads do not touch.
"""

import types
from functools import lru_cache

import warp as wp

from grainstress.backends.warp.accumulator import acc_type
from grainstress.backends.warp.prims import C3, F3, F4, I3, REAL
from grainstress.models.tensorial.warp import band
from grainstress.models.tensorial.warp.site import coef_value, layout, observer, uniform
from grainstress.models.tensorial.warp.spec import PARAMS, STREAM_COEF, STREAM_P, TF, TSpec, generator
from grainstress.models.tensorial.warp.tension import tension_rule


@lru_cache(maxsize=None)
def parent_pieces(spec: TSpec):
    """The per-parent pieces shared by the memory row (:func:`row_emitter`) and the register row
    (:mod:`.tensorial_register`), as a namespace:

    * ``V6``: the legs (T_t(+1), T_t(-1), T_t(0), T_x(+1), T_x(-1), T_x(0)) of one parent and channel;
    * ``WM``, ``PM``: the Philox words of the coefficient draws and of the three-leg p;
    * ``body(j, t, prm)``: the grain weight of column j of row t;
    * ``parent(jp, own, ft, fx, gt, gx, r, t, crow, bs, m, mp, cblk, pblk, calls, acc, prm)
      -> (L, Lg, m, mp, cblk, pblk, calls, acc)``: the legs of parent jp (in [0, W)) of row t for
      the loaded (ft, fx) and response (gt, gx) channels, its coefficients computed once (a band noise
      from its entry of ``bs``, the parent's band sums: :func:`.band.sums`), the
      Philox words of its block loaded when the block changes (``cblk``/``pblk``: the blocks
      held in m/mp; ``calls`` counts the loads), the outflow of an owned parent (``own``) summed
      into ``acc``;
    * ``child(jc, t, a2, a1, L, b2, b1, Lg, prm) -> (ct, cx, ht, hx)``: child jc of row t+1 from the
      legs of parents jc-1 (a2, b2), jc (a1, b1) and jc+1 (L, Lg), in the reference's order;
    * ``start(t, prm) -> (acc, calls, m, mp, cblk, pblk, crow)``: a row's empty sums and Philox words
      (no block held), and its coefficient row t // ℓ_t; ``ring() -> (a2, a1, b2, b1, s0, sg0)``: zero legs;
    * ``phases(m, prm, r, crow, calls) -> (m, calls)`` (band noises only, else None): the row's band phases
      loaded into m once, before its first parent (:func:`.band.loader`);
    * ``BV``, ``sums(m, j) -> BV``: the band sums of column j from the phases in m (:func:`.band.sums`).
    """
    real = REAL[spec.precision]
    V6 = wp.types.vector(length=6, dtype=real)
    # the column draws' rows, then (band noises) their phases' rows: band.rows
    WM, u = uniform(spec.precision, band.rows(spec)[2])
    PM, up = uniform(spec.precision, 1)
    coefs = [coef_value(spec, k, WM, u) for k in range(4)]      # eta, eta', mu, mu'
    words = _words(spec)
    body = _body(spec)
    legs = _legs(spec, V6)
    parent = _parent(spec, V6, WM, PM, up, coefs, words, legs)
    child, start, ring = _child_start_ring(spec, V6, WM, PM, body)
    phases = band.loader(spec) if spec.band else None
    return types.SimpleNamespace(V6=V6, WM=WM, PM=PM, body=body, parent=parent, child=child, start=start,
                                 ring=ring, phases=phases, BV=band.sums_type(spec), sums=band.sums(spec))


def _words(spec: TSpec):
    """``words(prm, r, blk, row, d, stream)``: the four Philox words of one call, as a vec4ui."""
    Params = PARAMS[spec.precision]
    philox = generator(spec)

    @wp.func
    def words(prm: Params, r: wp.uint32, blk: int, row: int, d: int, stream: int):
        w0, w1, w2, w3 = philox(wp.uint32(blk), wp.uint32(row), wp.uint32(d), wp.uint32(stream), prm.seed, r)
        return wp.vec4ui(w0, w1, w2, w3)

    return words


def _body(spec: TSpec):
    """``body(j, t, prm)``: the grain weight of column j of row t."""
    real, Params, pile = REAL[spec.precision], PARAMS[spec.precision], spec.pile

    @wp.func
    def body(j: int, t: int, prm: Params):
        """Grain weight of column j of row t (``TKernel.body``)."""
        v = prm.wg
        if wp.static(pile):
            inside = wp.abs(wp.float64(j) - prm.pile_center) <= (prm.pile_c * wp.float64(t + prm.pile_cap)
                                                                 + wp.float64(1e-9))
            v = wp.where(inside, prm.wg, real(0.0))
        return v

    return body


def _legs(spec: TSpec, V6):
    """``legs(ft, fx, dt, dx, eta, etap, mu, mup, r)``: the six legs of one parent and channel."""
    real, Fp = REAL[spec.precision], TF[spec.precision]
    mu_on, mup_on = not spec.coefs[2].absent, not spec.coefs[3].absent

    @wp.func
    def legs(ft: real, fx: real, dt: real, dx: real, eta: real, etap: real, mu: real, mup: real, r: real):
        """(T_t(+1), T_t(-1), T_t(0), T_x(+1), T_x(-1), T_x(0)) of one parent (``TKernel.emit``)."""
        rft = Fp.scaled_flux(r, etap, fx)
        if wp.static(mup_on):
            rft = Fp.scaled_flux2(r, etap, fx, mup, ft)
        rfx = Fp.scaled_flux(r, eta, ft)
        if wp.static(mu_on):
            rfx = Fp.scaled_flux2(r, eta, ft, mu, fx)
        tp = Fp.emit_plus(dt, ft, rft)
        tm = Fp.emit_minus(dt, ft, rft)
        xp = Fp.emit_plus(dx, fx, rfx)
        xm = Fp.emit_minus(dx, fx, rfx)
        return V6(tp, tm, Fp.emit_rest(ft, tp, tm), xp, xm, Fp.emit_rest(fx, xp, xm))

    return legs


def _parent(spec: TSpec, V6, WM, PM, up, coefs, words, legs):
    """``parent(...)``: the legs of one parent in both channels, its coefficients computed once, its
    Philox words loaded when its block changes, and its outflow (see :func:`parent_pieces`)."""
    real, W, K = REAL[spec.precision], spec.width, spec.K
    Fp = TF[spec.precision]
    Params = PARAMS[spec.precision]
    AV = acc_type(spec)
    BV = band.sums_type(spec)
    ND = len(spec.draws)
    eta_f, etap_f, mu_f, mup_f = coefs
    resp, outf, rp = spec.response, spec.outflow, spec.random_p
    nt = spec.no_tension != ""
    tension = tension_rule(spec, V6) if nt else None
    sl = spec.slots
    LL, LR, XL, XR = sl.get("LL", 0), sl.get("LR", 0), sl.get("XL", 0), sl.get("XR", 0)

    @wp.func
    def parent(jp: int, own: bool, ft: real, fx: real, gt: real, gx: real, r: wp.uint32, t: int, crow: int,
               bs: BV, m_in: WM, mp_in: PM, cblk_in: int, pblk_in: int, calls_in: int, acc_in: AV, prm: Params):
        m = WM(m_in)
        mp = PM(mp_in)
        cblk = cblk_in
        pblk = pblk_in
        calls = calls_in
        acc = AV(acc_in)
        # -- the parent's coefficients, once for both components and channels
        dt = prm.spread_t
        dx = prm.spread_x
        s = int(0)
        if wp.static(ND > 0):
            vc = jp
            if wp.static(spec.blocked):
                vc = jp // prm.corr_cols
            blk = vc // K
            if blk != cblk:
                for i in range(wp.static(ND)):
                    wv = words(prm, r, blk, crow, prm.draws[i], STREAM_COEF)
                    for q in range(wp.static(4)):
                        m[i, q] = wv[q]
                cblk = blk
                calls += ND
            s = vc % K
        eta = eta_f(m, s, jp, bs, prm)
        etap = etap_f(m, s, jp, bs, prm)
        mu = mu_f(m, s, jp, bs, prm)
        mup = mup_f(m, s, jp, bs, prm)
        if wp.static(rp):
            pb = jp // K
            if pb != pblk:
                wv = words(prm, r, pb, t, 0, STREAM_P)
                for q in range(wp.static(4)):
                    mp[0, q] = wv[q]
                pblk = pb
                calls += 1
            pp = Fp.p_uniform(up(mp, 0, jp % K), prm.p_max)
            dt = Fp.three_leg_spread(pp)
            eta = Fp.three_leg_eta(pp, prm.tan2)
        L = legs(ft, fx, dt, dx, eta, etap, mu, mup, prm.r)
        Lg = V6()
        if wp.static(resp):
            Lg = legs(gt, gx, dt, dx, eta, etap, mu, mup, prm.r)
        if wp.static(nt):
            L, Lg = tension(L, Lg, ft, fx, gt, gx)
        if wp.static(outf):
            if own:
                if jp == 0:
                    acc[LL] = acc[LL] + wp.float64(L[1])
                    acc[XL] = acc[XL] + wp.float64(L[4])
                if jp == W - 1:
                    acc[LR] = acc[LR] + wp.float64(L[0])
                    acc[XR] = acc[XR] + wp.float64(L[3])
        return L, Lg, m, mp, cblk, pblk, calls, acc

    return parent


def _child_start_ring(spec: TSpec, V6, WM, PM, body):
    """``child``, ``start`` and ``ring`` (see :func:`parent_pieces`)."""
    real, Fp, Params = REAL[spec.precision], TF[spec.precision], PARAMS[spec.precision]
    AV, resp = acc_type(spec), spec.response

    @wp.func
    def child(jc: int, t: int, a2: V6, a1: V6, L: V6, b2: V6, b1: V6, Lg: V6, prm: Params):
        # body + T(+1) of jc-1 + T(0) of jc + T(-1) of jc+1
        ct = Fp.child(body(jc, t + 1, prm), a2[0], a1[2], L[1])
        cx = Fp.child(real(0.0), a2[3], a1[5], L[4])
        ht = real(0.0)
        hx = real(0.0)
        if wp.static(resp):
            ht = Fp.child(real(0.0), b2[0], b1[2], Lg[1])
            hx = Fp.child(real(0.0), b2[3], b1[5], Lg[4])
        return ct, cx, ht, hx

    @wp.func
    def start(t: int, prm: Params):
        return AV(), int(0), WM(), PM(), int(-1), int(-1), t // prm.corr_rows

    @wp.func
    def ring():
        return V6(), V6(), V6(), V6(), V6(), V6()

    return child, start, ring


@lru_cache(maxsize=None)
def row_emitter(spec: TSpec):
    """``acc, calls = row(f, g, b, r, t, j0, j1, mu, hd, rd, pd, nf, prm, ...)``: children [j0, j1) of row t+1.

    A band noise's sums are computed on a block's first row (t % ℓ_t = 0) and read back from the cache
    channels of ``f`` on its other rows (:func:`.band.cache`; the thread stores the columns it owns)."""
    real, W = REAL[spec.precision], spec.width
    Params = PARAMS[spec.precision]
    pc = parent_pieces(spec)
    V6, parent, child, start, ring, phases = pc.V6, pc.parent, pc.child, pc.start, pc.ring, pc.phases
    load, store = layout(spec)
    observe = observer(spec)
    periodic, resp, has_band = spec.periodic, spec.response, bool(spec.band)
    A4 = wp.array4d(dtype=real)
    BV, sums = pc.BV, pc.sums
    cached, keep = band.cache(spec, load, store)

    @wp.func
    def row(f: A4, g: A4, b: int, r: wp.uint32, t: int, j0: int, j1: int, mu0: wp.float64, hd: int, rd: int,
            pd: int, nf: int, prm: Params, counts: C3, sxz: I3, rbuf: F3, rsbuf: F3, pbuf: F3, fbuf: F4):
        par = t % 2
        dst = 1 - par
        acc, calls, m, mp, cblk, pblk, crow = start(t, prm)
        fresh = False
        if wp.static(has_band):
            fresh = t % prm.corr_rows == 0      # the block's first row: its phases, its field
            if fresh:
                m, calls = phases(m, prm, r, crow, calls)
        # ring: legs of parents P-2 and P-1 (loaded channel a*, response channel b*); s*: parent 0's
        a2, a1, b2, b1, s0, sg0 = ring()
        for P in range(j0 - 1, j1 + 1):
            jp = P
            if wp.static(periodic):
                # P is in [-1, W]: one wrap at most
                if P < 0:
                    jp = P + W
                if P >= W:
                    jp = P - W
            L = V6()
            Lg = V6()
            # periodic: the right halo parent W is parent 0 again; a thread that visited parent 0
            # reuses its saved T(-1) legs instead of recomputing it (and its Philox words)
            again = False
            if wp.static(periodic):
                again = P == W and j0 == 0
            if jp >= 0 and jp < W and not again:
                gt = real(0.0)
                gx = real(0.0)
                if wp.static(resp):
                    gt = load(g, 0, par, jp, b)
                    gx = load(g, 1, par, jp, b)
                own = P >= j0 and P < j1
                bs = BV()
                if wp.static(has_band):
                    if fresh:
                        bs = sums(m, jp)
                        if own:
                            keep(f, jp, b, bs)
                    else:
                        bs = cached(f, jp, b)
                L, Lg, m, mp, cblk, pblk, calls, acc = parent(jp, own, load(f, 0, par, jp, b),
                                                              load(f, 1, par, jp, b), gt, gx, r, t, crow, bs, m,
                                                              mp, cblk, pblk, calls, acc, prm)
                if wp.static(periodic):
                    if P == 0:
                        s0 = L
                        sg0 = Lg
            R = L
            Rg = Lg
            if wp.static(periodic):
                if again:
                    R = s0
                    Rg = sg0
            if P >= j0 + 1:
                # child P-1: body + T(+1) of P-2 + T(0) of P-1 + T(-1) of P
                jc = P - 1
                ct, cx, ht, hx = child(jc, t, a2, a1, R, b2, b1, Rg, prm)
                store(f, 0, dst, jc, b, ct)
                store(f, 1, dst, jc, b, cx)
                if wp.static(resp):
                    store(g, 0, dst, jc, b, ht)
                    store(g, 1, dst, jc, b, hx)
                acc = observe(acc, ct, cx, ht, hx, jc, b, t + 1, mu0, hd, rd, pd, nf, prm, counts, sxz, rbuf,
                              rsbuf, pbuf, fbuf)
            a2 = a1
            a1 = L
            if wp.static(resp):
                b2 = b1
                b1 = Lg
        return acc, calls

    return row, pc.body
