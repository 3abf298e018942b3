"""The 2+1-D q-model kernels specialised on one :class:`~.spec.Spec`, compiled as one Warp module.

Thread geometry (``top`` and every ``row``): one thread per (realisation b, line segment g, strip s),
s fastest; the thread owns the S = ``spec.strip`` columns x0 = s·S .. x0 + S - 1 of the
``spec.segment`` lines y0 = g·Ly .. of the layer.  A batch of B realisations of W × W grains
launches B·(W/S)·⌈W/Ly⌉ threads per row: 262144 for B = 32, W = 1024 (S = 8 in float32, Ly = 16).

``row[c]``: row t+1 from row t for the row class c = t % period (the leg offsets of
:mod:`grainstress.formulae.lattice3d` are constants of the generated code), one launch per row,
rows double-buffered (read the parity t % 2, write the other).  Emission by a march along y:

* the thread visits the Ly + 1 parent lines jp = y0 - oyB .. y0 + Ly - 1 - oyA in increasing
  order (oyA, oyB = oyA + 1: the two y offsets of the legs), each with its S + 1 parents
  x0 - oxB .. x0 + S - oxB (the strip and one halo column, oxB the larger x offset);
* each parent's q's are computed **once** (:mod:`grainstress.models.qfamily.warp`), from one
  Philox call per draw and block of K = 4 (float32) or 2 (float64) neighbouring parents
  (:func:`grainstress.backends.warp.philox.layer_loader`: the layer keying of the NumPy reference);
  the halo parent costs one more call per draw and line (1/2 of the strip's calls at S = 2K), and
  the first line of a segment is the halo line (1/Ly of the work);
* the amounts of the legs that reach the *next* line (dy = oyB) wait in a ring of S + 1 parents
  (registers: every index is a compile-time constant); the child (i, jc = jp + oyA) is complete
  once its two parents of line jp are split: w_g + its legs in increasing k, the order of the
  NumPy reference (:mod:`grainstress.models.q3d.numpy`), then it is stored and observed.

So every grain's arithmetic is the reference's, operation by operation (no FMA contraction), and
the statistics differ from it only by the order of their float64 sums.  Per-thread partial sums
(:mod:`.site`) are written per row (``rows``) and folded in a fixed order by the host: no float
atomics, the same bits on every run and batch size.

Parents beyond open sides hold nothing (their amounts are 0; w + 0 = w).  ``top``: row 0 (depth 1),
w = w_g + overload (the random one from STREAM_OVERLOAD, draw 0, line j), g = δ at the source.
"""

import hashlib
import types
from functools import lru_cache

import warp as wp

from grainstress.backends.warp import philox
from grainstress.backends.warp.layers import lag_kernel
from grainstress.backends.warp.prims import C3, F3, F4, REAL
from grainstress.formulae.streams import STREAM_OVERLOAD
from grainstress.formulae.lattice3d import ROW_PERIOD
from grainstress.models.q3d.plan import STREAM_Q
from grainstress.models.q3d.warp import site
from grainstress.models.q3d.warp.spec import PARAMS, Spec

# max_unroll = 1: only the loops marked wp.static (the S + 1 parents of a line, legs, draws) unroll
MODULE_OPTIONS = {"fuse_fp": False, "enable_backward": False, "max_unroll": 1}


def class_offsets(spec: Spec, c: int) -> list[tuple[int, int]]:
    """(dx_k, dy_k) of the legs of a parent in a row of class c."""
    from grainstress.formulae import lattice3d
    from grainstress.formulae.bind import bind_modules
    import numpy as np

    L = bind_modules([lattice3d], {"real": np.float64, "select": np.where})
    return [(int(L.leg_offset_x(k, spec.code, c)), int(L.leg_offset_y(k, spec.code, c))) for k in range(spec.legs)]


def row_classes(spec: Spec) -> list[int]:
    """The distinct row kernels: one per row class whose offsets differ (square 0, 1; triangular 0, 2)."""
    seen, out = {}, []
    for c in range(ROW_PERIOD[spec.lattice]):
        key = tuple(class_offsets(spec, c))
        if key not in seen:
            seen[key] = c
            out.append(c)
    return out


def kernel_of_class(spec: Spec) -> list[int]:
    """For every row class, the index (into :func:`row_classes`) of the kernel that runs it."""
    classes = row_classes(spec)
    offs = [tuple(class_offsets(spec, c)) for c in classes]
    return [offs.index(tuple(class_offsets(spec, c))) for c in range(ROW_PERIOD[spec.lattice])]


@lru_cache(maxsize=32)
def build(spec: Spec) -> types.SimpleNamespace:
    name = "grainstress_q3d_warp_" + hashlib.sha1(repr(spec).encode()).hexdigest()[:16]
    wp.set_module_options(MODULE_OPTIONS, module=name)
    kernel = wp.kernel(enable_backward=False, module=name)
    rows = [_row_kernel(spec, c, kernel) for c in row_classes(spec)]
    out = types.SimpleNamespace(spec=spec, module=name, top=_top_kernel(spec, kernel), rows=rows,
                                kernel_of_class=kernel_of_class(spec))
    if spec.corr:
        load, _ = site.layout(spec)
        out.lags = lag_kernel(kernel, load, wp.array2d(dtype=REAL[spec.precision]), spec.width, spec.periodic)
    return out


def _top_kernel(spec: Spec, kernel):
    real, W, K, S, LY, NS = REAL[spec.precision], spec.width, spec.K, spec.strip, spec.segment, spec.nstrips
    Params = PARAMS[spec.precision]
    A2 = wp.array2d(dtype=real)
    N2 = wp.array2d(dtype=wp.int64)
    AV = site.acc_type(spec)
    _, store = site.layout(spec)
    observe, write = site.observer(spec), site.writer(spec)
    rnd, resp = spec.overload == "random", spec.response
    load1, u1 = philox.layer_loader(1, spec.rng), philox.uniform(spec.precision, 1)
    WO = philox.words_type(1)

    @kernel
    def top(wa: A2, ga: A2, r0: int, prm: Params, mu: wp.float64, s1: wp.float64, hd: int, rd: int,
            rows: F4, hub: F4, counts: C3, rbuf: F3, ncalls: N2):
        b, g, s = wp.tid()
        r = wp.uint32(r0 + b)
        x0 = s * S
        y0 = g * LY
        acc = AV()
        calls = int(0)
        for j in range(y0, wp.min(W, y0 + LY)):
            m = WO()
            for c in range(wp.static(S // K)):
                if wp.static(rnd):
                    m = load1(prm.seed, r, x0 // K + c, 0, j, STREAM_OVERLOAD)
                    calls += 1
                for ln in range(wp.static(K)):
                    i = x0 + c * K + ln
                    wv = prm.wg
                    if wp.static(spec.overload == "uniform"):
                        wv = wv + prm.ov_add
                    if wp.static(rnd):
                        wv = wv + (prm.ov_add + prm.ov_amp * (real(2.0) * u1(m, 0, ln) - real(1.0)))
                    store(wa, b, i, j, wv)
                    gv = real(0.0)
                    if wp.static(resp):
                        if i == prm.source and j == prm.source_y:
                            gv = real(1.0)
                        store(ga, b, i, j, gv)
                    acc = observe(acc, wv, gv, i, j, b, mu, s1, hd, rd, prm, counts, rbuf)
        write(acc, rows, 0, b, g * NS + s, hub, hd)
        ncalls[b, g * NS + s] = ncalls[b, g * NS + s] + wp.int64(calls)

    return top


def _strip_geometry(spec: Spec, c: int) -> types.SimpleNamespace:
    """Compile-time constants of row class ``c`` for one strip of S children (x0 .. x0 + S - 1).

    ``OXB``, ``OYA``, ``OYB``: the largest x offset and the y offsets of the legs; ``HALO``: the halo
    slot (x0 - 1 first, or x0 + S last) and ``HLANE`` its lane in its Philox block; ``PL``: the legs
    that reach the next line (the ring, ``NPL`` of them); child n takes leg k from slot n + ``DS[k]``
    (0 or 1) of this line (``CUR[k]``) or from the ring, column ``RI[k]``.
    """
    N, S, K = spec.legs, spec.strip, spec.K
    off = class_offsets(spec, c)
    dxs, dys = [o[0] for o in off], [o[1] for o in off]
    OXB, OYA, OYB = max(dxs), min(dys), max(dys)
    assert OXB - min(dxs) == 1 and OYB - OYA == 1, off
    PL = [k for k in range(N) if dys[k] == OYB]
    return types.SimpleNamespace(
        OXB=OXB, OYA=OYA, OYB=OYB, HALO=0 if OXB == 1 else S, HLANE=K - 1 if OXB == 1 else 0,
        PL=PL, NPL=len(PL), DS=[OXB - dxs[k] for k in range(N)], CUR=[dys[k] == OYA for k in range(N)],
        RI=[PL.index(k) if k in PL else 0 for k in range(N)])


def _first_line(spec: Spec, geo: types.SimpleNamespace, wrap, amounts, load_words, RM, WM):
    """``first_line``: the ring of a segment's halo line, the next-line legs of its S + 1 parents."""
    index, slot = site.indexed(spec)[:2]
    real, W, K, D, S = REAL[spec.precision], spec.width, spec.K, spec.draws, spec.strip
    periodic, resp, Params = spec.periodic, spec.response, PARAMS[spec.precision]
    A2 = wp.array2d(dtype=real)
    OXB, HALO, HLANE, PL, NPL = geo.OXB, geo.HALO, geo.HLANE, geo.PL, geo.NPL

    @wp.func
    def first_line(wa: A2, ga: A2, b: int, r: wp.uint32, t: int, s: int, x0: int, jp: int, hxw: int, hv: bool,
                   prm: Params):
        ring = RM()
        ringg = RM()
        jpw = wrap(jp)
        lv = wp.static(periodic) or (jp >= 0 and jp < W)
        mh = load_words(prm.seed, r, hxw // K, t, jpw, STREAM_Q)
        Th, Tgh = amounts(wa, ga, b, mh, HLANE, index(hxw, jpw), hv and lv, prm)
        m = WM()
        for sl in range(wp.static(S + 1)):
            T = Th
            Tg = Tgh
            if wp.static(sl != HALO):
                if wp.static((sl - OXB) % K == 0):
                    m = load_words(prm.seed, r, (x0 + wp.static(sl - OXB)) // K, t, jpw, STREAM_Q)
                T, Tg = amounts(wa, ga, b, m, wp.static((sl - OXB) % K), slot(s, wp.static(sl - OXB), jpw), lv,
                                prm)
            for p in range(wp.static(NPL)):
                ring[wp.static(sl), p] = T[wp.static(PL[p])]
                if wp.static(resp):
                    ringg[wp.static(sl), p] = Tg[wp.static(PL[p])]
        return ring, ringg, (S // K + 1) * D

    return first_line


def _row_kernel(spec: Spec, c: int, kernel):
    """``row``: the children of one line class c, one thread per (realisation, segment, strip), the legs of
    the previous line kept in a ring (:func:`_strip_geometry`)."""
    real, N, W, K, D = REAL[spec.precision], spec.legs, spec.width, spec.K, spec.draws
    S, LY, NS, periodic, resp = spec.strip, spec.segment, spec.nstrips, spec.periodic, spec.response
    Params = PARAMS[spec.precision]
    A2 = wp.array2d(dtype=real)
    N2 = wp.array2d(dtype=wp.int64)
    AV = site.acc_type(spec)
    TV = wp.types.vector(length=N, dtype=real)
    WM = philox.words_type(D)
    load_words = philox.layer_loader(D, spec.rng)
    amounts = site.parent(spec)
    split_of = site.split_values(spec)
    index, slot, _, store_at = site.indexed(spec)
    observe, write = site.observer(spec), site.writer(spec)
    geo = _strip_geometry(spec, c)
    OXB, OYA, OYB, HALO, HLANE = geo.OXB, geo.OYA, geo.OYB, geo.HALO, geo.HLANE
    load_line = site.line_loader(spec, HALO, OXB)
    prefetch = spec.prefetch
    PL, NPL, DS, CUR, RI = geo.PL, geo.NPL, geo.DS, geo.CUR, geo.RI
    RM = wp.types.matrix(shape=(S + 1, NPL), dtype=real)

    @wp.func
    def wrap(a: int):
        return ((a % W) + W) % W

    first_line = _first_line(spec, geo, wrap, amounts, load_words, RM, WM)

    @wp.func
    def line_parents(wa: A2, ga: A2, b: int, s: int, hxw: int, hv: bool, jj: int):
        """The S + 1 parents of line jj (wrapped; beyond open sides, 0) loaded together (prefetch)."""
        jw = wrap(jj)
        return load_line(wa, ga, b, s, index(hxw, jw), hv, jw, wp.static(periodic) or (jj >= 0 and jj < W))

    @kernel
    def row(wa: A2, wb: A2, ga: A2, gb: A2, r0: int, t: int, tl: int, prm: Params, mu: wp.float64,
            s1: wp.float64, hd: int, rd: int, rows: F4, hub: F4, counts: C3, rbuf: F3, ncalls: N2):
        b, g, s = wp.tid()
        r = wp.uint32(r0 + b)
        x0 = s * S
        y0 = g * LY
        acc = AV()
        hx = x0 - 1
        if wp.static(OXB == 0):
            hx = x0 + S
        hxw = wrap(hx)
        hv = wp.static(periodic) or (hx >= 0 and hx < W)
        ring, ringg, calls = first_line(wa, ga, b, r, t, s, x0, y0 - OYB, hxw, hv, prm)
        if wp.static(prefetch):              # the parents of the first line of the march, loaded together
            P, PG = line_parents(wa, ga, b, s, hxw, hv, y0 - OYB + 1)
        for l in range(1, LY + 1):
            jp = y0 - OYB + l
            jc = jp + OYA
            if jc >= W:
                break
            jpw = wrap(jp)
            lv = wp.static(periodic) or (jp >= 0 and jp < W)
            mh = load_words(prm.seed, r, hxw // K, t, jpw, STREAM_Q)
            calls += D
            if wp.static(prefetch):
                Pc = P
                PGc = PG
                if l < LY:                   # the next line's parents are in flight while this one splits
                    P, PG = line_parents(wa, ga, b, s, hxw, hv, jp + 1)
                Th, Tgh = split_of(mh, HLANE, Pc[HALO], PGc[HALO], prm)
            else:
                Th, Tgh = amounts(wa, ga, b, mh, HLANE, index(hxw, jpw), hv and lv, prm)
            m = WM()
            Tp = TV()            # the amounts of slot sl - 1 of this line (loaded, response)
            Tgp = TV()
            for sl in range(wp.static(S + 1)):
                T = Th
                Tg = Tgh
                if wp.static(sl != HALO):
                    if wp.static((sl - OXB) % K == 0):
                        m = load_words(prm.seed, r, (x0 + wp.static(sl - OXB)) // K, t, jpw, STREAM_Q)
                        calls += D
                    if wp.static(prefetch):
                        T, Tg = split_of(m, wp.static((sl - OXB) % K), Pc[sl], PGc[sl], prm)
                    else:
                        T, Tg = amounts(wa, ga, b, m, wp.static((sl - OXB) % K), slot(s, wp.static(sl - OXB), jpw),
                                        lv, prm)
                if wp.static(sl >= 1):
                    # child sl - 1 of line jc: both its parents of this line are split; w_g, then legs by k
                    v = prm.wg
                    vg = real(0.0)
                    for k in range(wp.static(N)):
                        if wp.static(CUR[k] and DS[k] == 1):
                            v = v + T[k]
                            if wp.static(resp):
                                vg = vg + Tg[k]
                        if wp.static(CUR[k] and DS[k] == 0):
                            v = v + Tp[k]
                            if wp.static(resp):
                                vg = vg + Tgp[k]
                        if wp.static(not CUR[k]):
                            v = v + ring[wp.static(sl - 1 + DS[k]), wp.static(RI[k])]
                            if wp.static(resp):
                                vg = vg + ringg[wp.static(sl - 1 + DS[k]), wp.static(RI[k])]
                    i = x0 + wp.static(sl - 1)
                    n = slot(s, wp.static(sl - 1), jc)
                    store_at(wb, b, n, v)
                    if wp.static(resp):
                        store_at(gb, b, n, vg)
                    acc = observe(acc, v, vg, i, jc, b, mu, s1, hd, rd, prm, counts, rbuf)
                    # slot sl - 1 of the previous line is read by no later child: it takes this line's
                    for p in range(wp.static(NPL)):
                        ring[wp.static(sl - 1), p] = Tp[wp.static(PL[p])]
                        if wp.static(resp):
                            ringg[wp.static(sl - 1), p] = Tgp[wp.static(PL[p])]
                Tp = T
                Tgp = Tg
            for p in range(wp.static(NPL)):
                ring[S, p] = Tp[wp.static(PL[p])]
                if wp.static(resp):
                    ringg[S, p] = Tgp[wp.static(PL[p])]
        write(acc, rows, tl, b, g * NS + s, hub, hd)
        ncalls[b, g * NS + s] = ncalls[b, g * NS + s] + wp.int64(calls)

    return row
