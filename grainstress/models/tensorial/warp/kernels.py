"""The tensorial kernels specialised on one :class:`~.tensorial_spec.TSpec`, compiled as one Warp module.

* ``top`` (batch, strips): row 0: F_t = w_g + overload (or the pile's body),
  F_x = 0; response g_t = δ(j - source), g_x = 0;
* ``sweep`` (batch): ``SWEEP``, one thread per realisation emits rows t0+1..t1
  (:func:`.tensorial_emit.row_emitter` over the whole row) and sums the response
  peaks of each new row; with ``REG`` the same launch keeps the row in registers
  (:mod:`.tensorial_register`) and touches the state buffers at t0 and t1 only (and
  g_t of each row, for the peaks, with a response);
* ``emit`` (batch, strips): ``ROWS``, row t+1 from row t, one launch per row;
* ``peak_row`` (batch): the response peaks of one completed row (after ``top``,
  and after each ``ROWS`` row);
* ``corr`` (batch, max_lag + 2): a(x) of F_t at one stored row (as the q-model's).

Layout and observers: :mod:`.tensorial_site`; emission: :mod:`.tensorial_emit`.
No float atomics (integer histogram counts only); FMA contraction off, so the
state is the NumPy reference's arithmetic operation by operation.
"""

import hashlib
import types
from functools import lru_cache

import warp as wp

from grainstress.formulae.streams import STREAM_OVERLOAD
from grainstress.backends.warp import philox
from grainstress.models.tensorial.warp import register as treg
from grainstress.backends.warp.accumulator import acc_type, row_writer
from grainstress.backends.warp.corr import corr_kernel
from grainstress.backends.warp.overload import overload_adder
from grainstress.backends.warp.prims import C3, F3, F4, I3, REAL
from grainstress.models.tensorial.warp.emit import row_emitter
from grainstress.models.tensorial.warp.site import layout, observer, uniform
from grainstress.models.tensorial.warp.spec import PARAMS, REG, ROWS, SWEEP, TF, TSpec


MODULE_OPTIONS = {"fuse_fp": False, "enable_backward": False, "max_unroll": 1}


@lru_cache(maxsize=64)
def build(spec: TSpec) -> types.SimpleNamespace:
    """The kernels of ``spec``: ``top``, ``peak_row``, the rows of its scheme (``sweep`` or ``emit``) and
    ``corr`` where the spec observes a correlation."""
    name = "grainstress_warp_tensorial_" + hashlib.sha1(repr(spec).encode()).hexdigest()[:16]
    wp.set_module_options(MODULE_OPTIONS, module=name)
    kernel = wp.kernel(enable_backward=False, module=name)
    pc = _pieces(spec)
    out = types.SimpleNamespace(spec=spec, module=name, top=_top(kernel, spec, pc))
    peak_store, out.peak_row = _peaks(kernel, spec, pc)
    if spec.scheme != ROWS:
        out.sweep = _sweep(kernel, spec, pc, peak_store)
    else:
        out.emit = _emit(kernel, spec, pc)
    if spec.corr:
        out.corr = _corr(kernel, spec, pc)
    return out


def _pieces(spec: TSpec) -> types.SimpleNamespace:
    """What the kernels of ``spec`` share: the accumulator, the state layout, the site observer and row
    writer, the row emission and the grain weight, the overload, and the array types of their arguments."""
    real = REAL[spec.precision]
    Params = PARAMS[spec.precision]
    AV = acc_type(spec)
    load, store = layout(spec)
    observe = observer(spec)
    write = row_writer(spec)
    row, body = row_emitter(spec)
    WO, u1 = uniform(spec.precision, 1)
    overload = overload_adder(spec.overload, real, Params, WO, u1)
    A4 = wp.array4d(dtype=real)
    I1 = wp.array(dtype=wp.int32)
    R1 = wp.array(dtype=wp.float64)
    N2 = wp.array2d(dtype=wp.int64)
    load1 = philox.loader(1, spec.rng)     # the overload's words, as the q-model's ``top``
    return types.SimpleNamespace(real=real, Params=Params, AV=AV, load=load, store=store, observe=observe,
                                 write=write, row=row, body=body, WO=WO, overload=overload, A4=A4, I1=I1,
                                 R1=R1, N2=N2, load1=load1)


def _top(kernel, spec: TSpec, pc):
    """``top`` (batch, strips): row 0, F_t = w_g + overload (or the pile's body), F_x = 0; g_t = δ(j - source)."""
    real, W, K, Params = pc.real, spec.width, spec.K, pc.Params
    AV, store, observe, write, body, WO, overload, load1 = (pc.AV, pc.store, pc.observe, pc.write, pc.body,
                                                            pc.WO, pc.overload, pc.load1)
    SWt, ov, resp = spec.strip, spec.overload, spec.response
    A4, I1, R1, N2 = pc.A4, pc.I1, pc.R1, pc.N2

    @kernel
    def top(f: A4, g: A4, r0: int, prm: Params, nominal: R1, hist_idx: I1, resp_idx: I1, pres_idx: I1,
            nf: int, rows: F4, hub: F4, counts: C3, sxz: I3, rbuf: F3, rsbuf: F3, pbuf: F3, fbuf: F4, ncalls: N2):
        b, s = wp.tid()
        r = wp.uint32(r0 + b)
        j0 = s * SWt
        j1 = wp.min(W, j0 + SWt)
        mu = nominal[0]
        hd = hist_idx[0]
        rd = resp_idx[0]
        pd = pres_idx[0]
        acc = AV()
        m = WO()
        calls = int(0)
        for c in range(j0 // K, (j1 + K - 1) // K):
            if wp.static(ov == "random"):
                m = load1(prm.seed, r, c, 0, STREAM_OVERLOAD)
                calls += 1
            for sl in range(wp.static(K)):
                j = c * K + sl
                if j >= j0 and j < j1:
                    wv = body(j, 0, prm)
                    wv = overload(wv, j, m, sl, prm)
                    store(f, 0, 0, j, b, wv)
                    store(f, 1, 0, j, b, real(0.0))
                    gv = real(0.0)
                    if wp.static(resp):
                        if j == prm.source:
                            gv = real(1.0)
                        store(g, 0, 0, j, b, gv)
                        store(g, 1, 0, j, b, real(0.0))
                    acc = observe(acc, wv, real(0.0), gv, real(0.0), j, b, 0, mu, hd, rd, pd, nf, prm, counts,
                                  sxz, rbuf, rsbuf, pbuf, fbuf)
        write(acc, rows, 0, b, s, hub, hd)
        ncalls[b, s] = ncalls[b, s] + wp.int64(calls)
    return top


def _peaks(kernel, spec: TSpec, pc):
    """(``peak_store``, ``peak_row``): the response peaks (m_h, X_h, V_h) of one completed row, two passes
    over the row as the reference's ``TensorObservers._peaks``; ``peak_row`` (batch) launches them."""
    W, Params, load, A4 = spec.width, pc.Params, pc.load, pc.A4
    O = TF["float64"]

    @wp.func
    def peak_pass(g: A4, par: int, b: int, prm: Params):
        """(m_-, X_-, V_-, m_+, X_+, V_+) of one completed response row, two passes as ``TensorObservers._peaks``."""
        m0 = wp.float64(0.0)
        a0 = wp.float64(0.0)
        m1 = wp.float64(0.0)
        a1 = wp.float64(0.0)
        for j in range(W):
            g64 = wp.float64(load(g, 0, par, j, b))
            x = O.centred_x(j, wp.float64(0.0), prm.source, W, prm.periodic)
            wl = g64 * O.half_weight(x, -1)
            wr = g64 * O.half_weight(x, 1)
            m0 = m0 + wl
            a0 = a0 + wl * x
            m1 = m1 + wr
            a1 = a1 + wr * x
        X0 = a0 / m0
        X1 = a1 / m1
        v0 = wp.float64(0.0)
        v1 = wp.float64(0.0)
        for j in range(W):
            g64 = wp.float64(load(g, 0, par, j, b))
            x = O.centred_x(j, wp.float64(0.0), prm.source, W, prm.periodic)
            d0 = x - X0
            d1 = x - X1
            v0 = v0 + g64 * O.half_weight(x, -1) * d0 * d0
            v1 = v1 + g64 * O.half_weight(x, 1) * d1 * d1
        return m0, X0, v0 / m0, m1, X1, v1 / m1

    @wp.func
    def peak_store(g: A4, par: int, b: int, tl: int, pk: F3, prm: Params):
        m0, X0, V0, m1, X1, V1 = peak_pass(g, par, b, prm)
        pk[tl, 0, b] = m0
        pk[tl, 1, b] = X0
        pk[tl, 2, b] = V0
        pk[tl, 3, b] = m1
        pk[tl, 4, b] = X1
        pk[tl, 5, b] = V1

    @kernel
    def peak_row(g: A4, par: int, tl: int, pk: F3, prm: Params):
        """The peaks of row ``par``'s response for every realisation (after ``top`` and each ``ROWS`` row)."""
        b = wp.tid()
        peak_store(g, par, b, tl, pk, prm)

    return peak_store, peak_row


def _sweep(kernel, spec: TSpec, pc, peak_store):
    """``sweep`` (batch), SWEEP or REG: one thread per realisation emits rows t0+1..t1 and sums the response
    peaks of each new row; with REG the row stays in registers (:mod:`.register`)."""
    W, Params, AV, row, write, resp = spec.width, pc.Params, pc.AV, pc.row, pc.write, spec.response
    A4, I1, R1, N2 = pc.A4, pc.I1, pc.R1, pc.N2
    reg = spec.scheme == REG
    rrow = treg.row_function(spec) if reg else None
    load_row, store_row = treg.row_io(spec) if reg else (None, None)
    VW = treg.vector_type(spec) if reg else None

    @kernel
    def sweep(f: A4, g: A4, r0: int, t0: int, t1: int, prm: Params, nominal: R1, hist_idx: I1,
              resp_idx: I1, pres_idx: I1, nf: int, rows: F4, hub: F4, counts: C3, sxz: I3, rbuf: F3,
              rsbuf: F3, pbuf: F3, fbuf: F4, ncalls: N2, pk: F3):
        b = wp.tid()
        r = wp.uint32(r0 + b)
        calls = wp.int64(0)
        if wp.static(reg):
            # REG: the row in registers, loaded at t0 (stored at t1)
            gt = VW()
            gx = VW()
            ft = load_row(f, 0, t0 % 2, b)
            fx = load_row(f, 1, t0 % 2, b)
            if wp.static(resp):
                gt = load_row(g, 0, t0 % 2, b)
                gx = load_row(g, 1, t0 % 2, b)
        for t in range(t0, t1):
            hd = hist_idx[t + 1]
            acc = AV()
            c = int(0)
            if wp.static(reg):
                ft, fx, gt, gx, acc, c = rrow(ft, fx, gt, gx, b, r, t, nominal[t + 1], hd, resp_idx[t + 1],
                                              pres_idx[t + 1], nf, prm, counts, sxz, rbuf, rsbuf, pbuf, fbuf)
                if wp.static(resp):
                    # the peaks sum the completed g_t row twice: from the state buffer
                    store_row(g, 0, (t + 1) % 2, b, gt)
            else:
                acc, c = row(f, g, b, r, t, 0, W, nominal[t + 1], hd, resp_idx[t + 1], pres_idx[t + 1], nf,
                             prm, counts, sxz, rbuf, rsbuf, pbuf, fbuf)
            write(acc, rows, t - t0, b, 0, hub, hd)
            if wp.static(resp):
                peak_store(g, (t + 1) % 2, b, t - t0, pk, prm)
            calls += wp.int64(c)
        if wp.static(reg):
            store_row(f, 0, t1 % 2, b, ft)
            store_row(f, 1, t1 % 2, b, fx)
            if wp.static(resp):
                store_row(g, 0, t1 % 2, b, gt)
                store_row(g, 1, t1 % 2, b, gx)
        ncalls[b, 0] = ncalls[b, 0] + calls

    return sweep


def _emit(kernel, spec: TSpec, pc):
    """``emit`` (batch, strips), ROWS: row t+1 from row t, one launch per row."""
    W, SWt, Params, row, write = spec.width, spec.strip, pc.Params, pc.row, pc.write
    A4, I1, R1, N2 = pc.A4, pc.I1, pc.R1, pc.N2

    @kernel
    def emit(f: A4, g: A4, r0: int, t: int, t0: int, prm: Params, nominal: R1, hist_idx: I1,
             resp_idx: I1, pres_idx: I1, nf: int, rows: F4, hub: F4, counts: C3, sxz: I3, rbuf: F3,
             rsbuf: F3, pbuf: F3, fbuf: F4, ncalls: N2):
        b, s = wp.tid()
        r = wp.uint32(r0 + b)
        hd = hist_idx[t + 1]
        j0 = s * SWt
        acc, c = row(f, g, b, r, t, j0, wp.min(W, j0 + SWt), nominal[t + 1], hd, resp_idx[t + 1],
                     pres_idx[t + 1], nf, prm, counts, sxz, rbuf, rsbuf, pbuf, fbuf)
        write(acc, rows, t - t0, b, s, hub, hd)
        ncalls[b, s] = ncalls[b, s] + wp.int64(c)

    return emit


def _corr(kernel, spec: TSpec, pc):
    """``corr`` (batch, max_lag + 2): a(x) of F_t at one stored row (as the q-model's)."""
    load, A4 = pc.load, pc.A4

    @wp.func
    def load_t(buf: A4, par: int, j: int, b: int):
        """F_t (component 0) of the stored row: what a(x) correlates."""
        return load(buf, 0, par, j, b)

    return corr_kernel(kernel, load_t, A4, spec.width, spec.periodic)


__all__ = ["build", "MODULE_OPTIONS", "SWEEP", "REG", "ROWS"]
