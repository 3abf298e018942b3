"""The kernels specialised on one :class:`~.spec.Spec`, compiled together as one Warp module.

* ``top``  (batch, strips): row 0 (depth 1): w = w_g + overload, g = δ(j - source);
* ``sweep`` (batch): ``SWEEP`` scheme, one thread per realisation emits rows
  t0+1..t1 in one launch (:func:`strip.row_emitters` ``whole_row``); with the
  ``REG`` scheme the same launch keeps the row in registers
  (:mod:`.register`) and touches the state buffers only at t0 and t1;
* ``emit`` (batch, strips): ``ROWS`` scheme, row t+1 from row t, one launch per row;
* ``tiles`` (batch, strips): ``TILE`` scheme, rows ta+1..tb (tb - ta odd, at most
  ``tile_rows``) of each strip from a window of row ta held in registers (:mod:`.tile`);
* ``press`` (batch, width): only with a pressure profile, pbuf[pd, j, b] = w_j of the
  row stored at a pressure depth (the chunks of rows are cut there);
* ``corr`` (batch, max_lag + 2): a(x) = mean_i δw_i·δw_{i+x} of one stored row
  (circular lags with periodic sides, the W-x pairs with open ones), and
  mean_i δw_i in the last column.

Every kernel writes per-thread partial sums, never a float atomic: the
per-granule reductions (:mod:`.reduce`) then run in a fixed order, so results
are bitwise reproducible run to run.  Floating-point contraction (FMA
fusion) is off, so the arithmetic is the NumPy reference's, operation by
operation, on CPU and GPU alike.
"""

import hashlib
import types
from functools import lru_cache

import warp as wp

from grainstress.formulae.streams import STREAM_OVERLOAD
from grainstress.models.q.warp import features
from grainstress.backends.warp import philox
from grainstress.models.q.warp import register
from grainstress.models.q.warp import site
from grainstress.models.q.warp import strip
from grainstress.models.q.warp import tile
from grainstress.backends.warp.corr import corr_kernel
from grainstress.backends.warp.overload import overload_adder
from grainstress.backends.warp.prims import C3, F3, F4, REAL
from grainstress.models.q.warp.spec import PARAMS, REG, ROWS, SWEEP, TILE, Spec

# max_unroll = 1: only loops marked wp.static (legs, draws, K columns of a block) unroll;
# the block loop and the correlation loops stay loops (unrolling them multiplies compile time)
MODULE_OPTIONS = {"fuse_fp": False, "enable_backward": False, "max_unroll": 1}


@lru_cache(maxsize=64)
def build(spec: Spec) -> types.SimpleNamespace:
    """The kernels of ``spec``: ``top``, the rows of its scheme (``sweep``, ``tiles`` or ``emit``), and
    ``press`` and ``corr`` where the spec observes them."""
    name = "grainstress_warp_" + hashlib.sha1(repr(spec).encode()).hexdigest()[:16]
    wp.set_module_options(MODULE_OPTIONS, module=name)
    kernel = wp.kernel(enable_backward=False, module=name)
    pc = _pieces(spec)
    out = types.SimpleNamespace(spec=spec, module=name, top=_top(kernel, spec, pc))
    if spec.scheme == SWEEP:
        out.sweep = _sweep(kernel, spec, pc)
    elif spec.scheme == REG:
        out.sweep = _register_sweep(kernel, spec, pc)
    elif spec.scheme == TILE:
        out.tiles, out.tile_rows = _tiles(kernel, spec, pc)
    else:
        out.emit = _emit(kernel, spec, pc)
    if spec.pressure:
        out.press = _press(kernel, spec, pc)
    if spec.corr:
        out.corr = corr_kernel(kernel, pc.load, pc.A3, spec.width, spec.periodic)
    return out


def _pieces(spec: Spec) -> types.SimpleNamespace:
    """What the kernels of ``spec`` share: the accumulator, the state layout, the site observer and row
    writer, the emission functions and the overload, and the array types of their arguments."""
    real = REAL[spec.precision]
    Params = PARAMS[spec.precision]
    AV = site.acc_type(spec)
    load, store = site.layout(spec)
    observe = site.observer(spec)
    write = site.row_writer(spec)
    whole_row, strip_row = strip.row_emitters(spec)
    load1 = philox.loader(1, spec.rng)
    WO = philox.words_type(1)
    u1 = philox.uniform(spec.precision, 1)
    overload = overload_adder(spec.overload, real, Params, WO, u1)
    return types.SimpleNamespace(real=real, Params=Params, AV=AV, load=load, store=store, observe=observe,
                                 write=write, whole_row=whole_row, strip_row=strip_row, load1=load1, WO=WO,
                                 overload=overload, A3=wp.array3d(dtype=real), I1=wp.array(dtype=wp.int32),
                                 R1=wp.array(dtype=wp.float64), N2=wp.array2d(dtype=wp.int64))


def _top(kernel, spec: Spec, pc):
    """``top`` (batch, strips): row 0 (depth 1), w = w_g + overload, g = δ(j - source)."""
    real, W, K, Params = pc.real, spec.width, spec.K, pc.Params
    AV, store, observe, write, load1, WO, overload = pc.AV, pc.store, pc.observe, pc.write, pc.load1, pc.WO, pc.overload
    SWt, ov, resp = spec.strip, spec.overload, spec.response
    A3, I1, R1, N2 = pc.A3, pc.I1, pc.R1, pc.N2

    @kernel
    def top(w: A3, g: A3, r0: int, prm: Params, nominal: R1, xshift: R1, hist_idx: I1, resp_idx: I1,
            nf: int, rows: F4, hub: F4, counts: C3, rbuf: F3, fbuf: F4, ncalls: N2):
        b, s = wp.tid()
        r = wp.uint32(r0 + b)
        j0 = s * SWt
        j1 = wp.min(W, j0 + SWt)
        mu = nominal[0]
        xs = xshift[0]
        hd = hist_idx[0]
        rd = resp_idx[0]
        acc = AV()
        m = WO()
        calls = int(0)
        for c in range(j0 // K, (j1 + K - 1) // K):
            if wp.static(ov == "random"):
                m = load1(prm.seed, r, c, 0, STREAM_OVERLOAD)
                calls += 1
            for sl in range(wp.static(K)):
                j = c * K + sl
                if j < j1:
                    wv = prm.wg
                    if wp.static(bool(spec.pile)):
                        wv = wp.static(features.body(spec) if spec.pile else None)(j, xs, 0, prm.wg)
                    wv = overload(wv, j, m, sl, prm)
                    store(w, 0, j, b, wv)
                    gv = real(0.0)
                    if wp.static(resp):
                        if j == prm.source:
                            gv = real(1.0)
                        store(g, 0, j, b, gv)
                    acc = observe(acc, wv, gv, j, b, 0, mu, xs, hd, rd, nf, prm, counts, rbuf, fbuf)
        write(acc, rows, 0, b, s, hub, hd)
        ncalls[b, s] = ncalls[b, s] + wp.int64(calls)

    return top


def _sweep(kernel, spec: Spec, pc):
    """``sweep`` (batch), SWEEP: one thread per realisation emits rows t0+1..t1 (``strip.whole_row``)."""
    Params, whole_row, write = pc.Params, pc.whole_row, pc.write
    A3, I1, R1, N2 = pc.A3, pc.I1, pc.R1, pc.N2

    @kernel
    def sweep(w: A3, g: A3, r0: int, t0: int, t1: int, prm: Params, nominal: R1, xshift: R1,
              hist_idx: I1, resp_idx: I1, nf: int, rows: F4, hub: F4, counts: C3, rbuf: F3, fbuf: F4,
              ncalls: N2, n_tiles: int):
        b = wp.tid()
        r = wp.uint32(r0 + b)
        calls = wp.int64(0)
        for t in range(t0, t1):
            hd = hist_idx[t + 1]
            acc, c = whole_row(w, g, b, r, t, n_tiles, nominal[t + 1], xshift[t + 1], hd, resp_idx[t + 1], nf,
                               prm, counts, rbuf, fbuf)
            write(acc, rows, t - t0, b, 0, hub, hd)
            calls += wp.int64(c)
        ncalls[b, 0] = ncalls[b, 0] + calls

    return sweep


def _register_sweep(kernel, spec: Spec, pc):
    """``sweep`` (batch), REG: the SWEEP launch with the row in registers (:mod:`.register`)."""
    Params, AV, write, resp = pc.Params, pc.AV, pc.write, spec.response
    A3, I1, R1, N2 = pc.A3, pc.I1, pc.R1, pc.N2
    row0, row1 = register.row_functions(spec)
    one = row0 is row1
    load_row, store_row = register.row_io(spec)
    VW = register.vector_type(spec)

    @kernel
    def sweep(w: A3, g: A3, r0: int, t0: int, t1: int, prm: Params, nominal: R1, xshift: R1,
              hist_idx: I1, resp_idx: I1, nf: int, rows: F4, hub: F4, counts: C3, rbuf: F3, fbuf: F4,
              ncalls: N2, n_tiles: int):
        b = wp.tid()
        r = wp.uint32(r0 + b)
        calls = wp.int64(0)
        v = load_row(w, t0 % 2, b)
        vg = VW()
        if wp.static(resp):
            vg = load_row(g, t0 % 2, b)
        for t in range(t0, t1):
            hd = hist_idx[t + 1]
            acc = AV()
            c = int(0)
            if wp.static(one):
                v, vg, acc, c = row0(v, vg, b, r, t, nominal[t + 1], xshift[t + 1], hd, resp_idx[t + 1], nf,
                                     prm, counts, rbuf, fbuf)
            elif t % 2 == 0:
                v, vg, acc, c = row0(v, vg, b, r, t, nominal[t + 1], xshift[t + 1], hd, resp_idx[t + 1], nf,
                                     prm, counts, rbuf, fbuf)
            else:
                v, vg, acc, c = row1(v, vg, b, r, t, nominal[t + 1], xshift[t + 1], hd, resp_idx[t + 1], nf,
                                     prm, counts, rbuf, fbuf)
            write(acc, rows, t - t0, b, 0, hub, hd)
            calls += wp.int64(c)
        store_row(w, t1 % 2, b, v)
        if wp.static(resp):
            store_row(g, t1 % 2, b, vg)
        ncalls[b, 0] = ncalls[b, 0] + calls

    return sweep


def _tiles(kernel, spec: Spec, pc):
    """(``tiles``, rows per launch): TILE, rows ta+1..tb of each strip from a window in registers
    (:mod:`.tile`)."""
    Params, AV, write, resp = pc.Params, pc.AV, pc.write, spec.response
    A3, I1, R1, N2 = pc.A3, pc.I1, pc.R1, pc.N2
    # odd N: the offsets do not depend on the row's parity, so one row function serves both
    trow0, trow1 = tile.row_function(spec, 0), tile.row_function(spec, 0 if spec.legs % 2 else 1)
    tone = trow0 is trow1
    load_window, store_strip = tile.window_io(spec)
    VV = tile.window_type(spec)
    geo = tile.geometry_of(spec)
    TS, THL = geo.S, geo.hL

    @kernel
    def tiles(w: A3, g: A3, r0: int, ta: int, tb: int, t0: int, prm: Params, nominal: R1, xshift: R1,
              hist_idx: I1, resp_idx: I1, nf: int, rows: F4, hub: F4, counts: C3, rbuf: F3, fbuf: F4,
              ncalls: N2):
        b, s = wp.tid()
        r = wp.uint32(r0 + b)
        j0 = s * TS - THL
        calls = wp.int64(0)
        x = load_window(w, ta % 2, b, j0)
        xg = VV()
        if wp.static(resp):
            xg = load_window(g, ta % 2, b, j0)
        for t in range(ta, tb):
            hd = hist_idx[t + 1]
            acc = AV()
            c = int(0)
            if wp.static(tone) or t % 2 == 0:
                x, xg, acc, c = trow0(x, xg, b, r, t, j0, nominal[t + 1], xshift[t + 1], hd, resp_idx[t + 1],
                                      nf, prm, counts, rbuf, fbuf)
            else:
                x, xg, acc, c = trow1(x, xg, b, r, t, j0, nominal[t + 1], xshift[t + 1], hd, resp_idx[t + 1],
                                      nf, prm, counts, rbuf, fbuf)
            write(acc, rows, t - t0, b, s, hub, hd)
            calls += wp.int64(c)
        store_strip(w, tb % 2, b, j0, x)
        if wp.static(resp):
            store_strip(g, tb % 2, b, j0, xg)
        ncalls[b, s] = ncalls[b, s] + calls

    return tiles, geo.T


def _emit(kernel, spec: Spec, pc):
    """``emit`` (batch, strips), ROWS: row t+1 from row t, one launch per row (``strip.strip``)."""
    W, SW, Params, strip_row, write = spec.width, spec.strip, pc.Params, pc.strip_row, pc.write
    A3, I1, R1, N2 = pc.A3, pc.I1, pc.R1, pc.N2

    @kernel
    def emit(w: A3, g: A3, r0: int, t: int, t0: int, prm: Params, nominal: R1, xshift: R1,
             hist_idx: I1, resp_idx: I1, nf: int, rows: F4, hub: F4, counts: C3, rbuf: F3, fbuf: F4,
             ncalls: N2):
        b, s = wp.tid()
        r = wp.uint32(r0 + b)
        hd = hist_idx[t + 1]
        j0 = s * SW
        acc, c = strip_row(w, g, b, r, t, j0, wp.min(W, j0 + SW), nominal[t + 1], xshift[t + 1], hd,
                           resp_idx[t + 1], nf, prm, counts, rbuf, fbuf)
        write(acc, rows, t - t0, b, s, hub, hd)
        ncalls[b, s] = ncalls[b, s] + wp.int64(c)

    return emit


def _press(kernel, spec: Spec, pc):
    """``press`` (batch, width): pbuf[pd, j, b] = w_j of the row stored at a pressure depth."""
    load, A3 = pc.load, pc.A3

    @kernel
    def press(w: A3, par: int, pd: int, pbuf: F3):
        """pbuf[pd, j, b] = w_j of the stored row (parity par): the pressure profile at one depth."""
        b, j = wp.tid()
        pbuf[pd, j, b] = wp.float64(load(w, par, j, b))

    return press


__all__ = ["build", "ROWS", "SWEEP"]
