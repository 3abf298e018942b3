"""Per-grain pieces of the 2+1-D Warp kernels: the state layout, one parent's amounts, the observers.

State layout: one array per row parity, shape (batch, W·W); grain (i, j) of a realisation lives
at j·W + (i % S)·NS + i // S (S = ``spec.strip`` columns per thread, NS = W / S strips), so that
the threads of one line segment, which own neighbouring strips, touch neighbouring addresses
(coalesced) whatever the batch.

Observers of one grain (exactly what :mod:`grainstress.backends.numpy.observe_layers` measures, in
float64): shifted sums of w - <w>_d (profile), the histogram bin of u = w/<w>_d (an integer
atomic: exact and order-free) and shifted sums of u - 1, the centroid sums Σ g·x and Σ g·y with
(x, y) the grain's horizontal position about the source (:mod:`grainstress.observables.radial`),
and g itself at the response depths (``rbuf[rd, j·W + i, b]``, natural [y][x] order).
"""

import typing
from functools import lru_cache

import warp as wp

from grainstress.backends.warp import philox
from grainstress.backends.warp.accumulator import hist_counter, pair_adder
from grainstress.backends.warp.prims import O, REAL, _wrapper, namespace
from grainstress.formulae import lattice3d
from grainstress.formulae.bind import bind_modules
from grainstress.models.q3d.warp.spec import PARAMS, Spec
from grainstress.models.qfamily import warp as family

L64 = bind_modules([lattice3d], namespace("float64"), wrap=_wrapper("float64_layers"), annotate=typing.Any)
"""The 2+1-D geometry formulae as ``wp.func`` in float64 (the observers' precision)."""


def acc_type(spec: Spec):
    return wp.types.vector(length=spec.slots["n"], dtype=wp.float64)


@lru_cache(maxsize=None)
def layout(spec: Spec):
    """``(load(buf, b, i, j), store(buf, b, i, j, v))`` on the strip-interleaved layout (:func:`indexed`)."""
    real = REAL[spec.precision]
    A2 = wp.array2d(dtype=real)
    index = indexed(spec)[0]

    @wp.func
    def load(buf: A2, b: int, i: int, j: int):
        return buf[b, index(i, j)]

    @wp.func
    def store(buf: A2, b: int, i: int, j: int, v: real):
        buf[b, index(i, j)] = v

    return load, store


@lru_cache(maxsize=None)
def indexed(spec: Spec):
    """``(index(i, j), slot(s, k, j), load_at(buf, b, n), store_at(buf, b, n, v))``: the same layout by index.

    ``slot`` is the index of column s·S + k of line j for 0 <= k < S, the columns a thread owns: with k a
    compile-time constant it is j·W + s plus a constant, where ``index`` (any column, e.g. a wrapped halo)
    computes i % S and i // S of a signed i.  The row kernels address their strip this way (the same
    addresses, so the same bits): it saves that arithmetic.  Warp's own indexing remains (a test for a
    negative index and a 64-bit multiply by the array's run-time stride; what each costs:
    benchmarks/sass_budget.py, benchmarks/RESULTS.md section 0).
    """
    real, W, S, NS = REAL[spec.precision], spec.width, spec.strip, spec.nstrips
    A2 = wp.array2d(dtype=real)

    @wp.func
    def index(i: int, j: int):
        return j * W + (i % S) * NS + i // S

    @wp.func
    def slot(s: int, k: int, j: int):
        return j * W + k * NS + s

    @wp.func
    def load_at(buf: A2, b: int, n: int):
        return buf[b, n]

    @wp.func
    def store_at(buf: A2, b: int, n: int, v: real):
        buf[b, n] = v

    return index, slot, load_at, store_at


@lru_cache(maxsize=None)
def split_values(spec: Spec):
    """``T, Tg = split_of(m, lane, wv, gv, prm)``: the leg amounts of a parent holding ``wv`` (and ``gv``, the
    response channel) from the Philox words ``m`` of its block (lane ``lane``)."""
    real, N, D = REAL[spec.precision], spec.legs, spec.draws
    Params = PARAMS[spec.precision]
    WM = philox.words_type(D)
    TV = wp.types.vector(length=N, dtype=real)
    q_of = family.fractions(spec.family, spec.precision, D, 0, Params)
    split = family.amounts(N, spec.precision)
    resp = spec.response

    @wp.func
    def split_of(m: WM, lane: int, wv: real, gv: real, prm: Params):
        q = q_of(m, lane, prm)
        Tg = TV()
        if wp.static(resp):
            Tg = split(q, gv)
        return split(q, wv), Tg

    return split_of


@lru_cache(maxsize=None)
def parent(spec: Spec):
    """``T, Tg = amounts(wa, ga, b, m, lane, n, valid, prm)``: the leg amounts of the parent at index n of
    the layout (:func:`indexed`; loaded channel and response) from the Philox words ``m`` of its block; a
    parent outside open sides (``valid`` false) holds nothing and sends nothing."""
    real = REAL[spec.precision]
    A2 = wp.array2d(dtype=real)
    Params = PARAMS[spec.precision]
    WM = philox.words_type(spec.draws)
    split_of = split_values(spec)
    load_at = indexed(spec)[2]
    resp = spec.response

    @wp.func
    def amounts(wa: A2, ga: A2, b: int, m: WM, lane: int, n: int, valid: bool, prm: Params):
        wv = real(0.0)
        gv = real(0.0)
        if valid:
            wv = load_at(wa, b, n)
            if wp.static(resp):
                gv = load_at(ga, b, n)
        return split_of(m, lane, wv, gv, prm)

    return amounts


@lru_cache(maxsize=None)
def line_loader(spec: Spec, halo: int, oxb: int):
    """``P, PG = load_line(wa, ga, b, s, hn, hv, jpw, lv)``: the S + 1 parents of a thread's strip on one line
    (slot ``halo`` is the halo column at index hn, valid with hv; slot sl otherwise is column s·S + sl - oxb),
    loaded together, 0 where a parent lies beyond open sides (``lv``: the line is inside).  The row kernels
    with ``spec.prefetch`` load line l + 1 this way while they split line l, so that a line's loads are in
    flight during the previous line's arithmetic."""
    real, S = REAL[spec.precision], spec.strip
    A2 = wp.array2d(dtype=real)
    PV = wp.types.vector(length=S + 1, dtype=real)
    _, slot, load_at, _ = indexed(spec)
    resp = spec.response

    @wp.func
    def load_line(wa: A2, ga: A2, b: int, s: int, hn: int, hv: bool, jpw: int, lv: bool):
        P = PV()
        PG = PV()
        for sl in range(wp.static(S + 1)):
            if wp.static(sl == halo):
                if hv and lv:
                    P[sl] = load_at(wa, b, hn)
                    if wp.static(resp):
                        PG[sl] = load_at(ga, b, hn)
            else:
                if lv:
                    n = slot(s, wp.static(sl - oxb), jpw)
                    P[sl] = load_at(wa, b, n)
                    if wp.static(resp):
                        PG[sl] = load_at(ga, b, n)
        return P, PG

    return load_line


@lru_cache(maxsize=None)
def observer(spec: Spec):
    """``acc = observe(acc, w, g, i, j, b, mu, s1, hd, rd, prm, counts, rbuf)``: the observers of grain
    (i, j) of a row with nominal mean ``mu`` and shift ``s1``; hd/rd its histogram/response depth
    index or -1."""
    real, AV, W, code = REAL[spec.precision], acc_type(spec), spec.width, spec.code
    Params = PARAMS[spec.precision]
    sl = spec.slots
    CX, CY = sl.get("CX", 0), sl.get("CY", 0)
    profile = pair_adder(AV, sl.get("S1", 0), sl.get("S2", 0))
    count = hist_counter(AV, O.hist_bin, sl.get("HS1", 0), sl.get("HS2", 0))

    @wp.func
    def observe(acc: AV, wv: real, gv: real, i: int, j: int, b: int, mu: wp.float64, s1: wp.float64,
                hd: int, rd: int, prm: Params, counts: wp.array3d(dtype=wp.int64),
                rbuf: wp.array3d(dtype=wp.float64)):
        w64 = wp.float64(wv)
        if wp.static(spec.profile):
            acc = profile(acc, w64 - mu)
        if wp.static(spec.hist):
            if hd >= 0:
                acc = count(acc, w64, mu, b, hd, prm.bpu, prm.bins, counts)
        if wp.static(spec.response):
            g64 = wp.float64(gv)
            a = O.centred_x(i, s1, prm.source, W, prm.periodic)
            c = O.centred_x(j, s1, prm.source_y, W, prm.periodic)
            acc[CX] = acc[CX] + g64 * L64.physical_x(a, c, code)
            acc[CY] = acc[CY] + g64 * L64.physical_y(a, c, code)
            if rd >= 0:
                rbuf[rd, j * W + i, b] = g64
        return acc

    return observe


@lru_cache(maxsize=None)
def writer(spec: Spec):
    """``write(acc, rows, tl, b, th, hub, hd)``: one thread's sums of a row (rows[tl, slot, b, th]) and, at
    a histogram depth, its histogram sums (hub[hd, slot, b, th])."""
    AV = acc_type(spec)
    sl = spec.slots
    n_row, HS = sl["n_row"], sl.get("HS1", 0)

    @wp.func
    def write(acc: AV, rows: wp.array4d(dtype=wp.float64), tl: int, b: int, th: int,
              hub: wp.array4d(dtype=wp.float64), hd: int):
        for a in range(wp.static(n_row)):
            rows[tl, a, b, th] = acc[a]
        if wp.static(spec.hist):
            if hd >= 0:
                hub[hd, 0, b, th] = acc[HS]
                hub[hd, 1, b, th] = acc[HS + 1]

    return write
