"""The register-resident row of the tensorial models on narrow silos (scheme ``REG``).

``SWEEP`` (one thread per realisation, every row of a chunk in one launch) with the row in registers:
F_t and F_x (and g_t, g_x with a response) are local ``wp.vec`` of length W indexed by compile-time
constants (the parent loop is unrolled with ``wp.static``), read from the SWEEP buffers
(:func:`.site.layout`) at the start of a chunk and written back at its end, where the correlation
kernel and the next chunk read them.  Narrow silos are memory bound in SWEEP; in registers the row
costs no memory traffic per row (but g_t, which the response peaks read back from the state buffer).

The row is :func:`.emit.row_emitter`'s over the whole row, built from the same per-parent pieces
(:func:`.emit.parent_pieces`): parents -1..W are visited in increasing order and child j is written in
place as soon as parent j+1 has been read (child j needs no parent beyond j+1); with periodic sides
parent W is parent 0 again, completed from its saved T(-1) legs.  Hence the same arithmetic in the same
order, the same Philox counters and the same observer order as the memory row: bit-identical to SWEEP.

:func:`fits`: the W·2 components·channels state values take at most :data:`MAX_REGISTERS` 32-bit
registers (two per float64 value) for the automatic choice, :data:`FORCED_MAX_REGISTERS` when
``GRAINSTRESS_WARP_SCHEME = reg`` forces it (compile time grows with W; registers may spill), so that a
benchmark can time it beyond the automatic bound.  The bound was chosen from the H100 rates of
benchmarks/RESULTS.md.
"""

from functools import lru_cache

import warp as wp

from grainstress.backends.warp.prims import C3, F3, F4, I3, REAL
from grainstress.models.tensorial.warp.emit import parent_pieces
from grainstress.models.tensorial.warp.site import acc_type, layout, observer
from grainstress.models.tensorial.warp.spec import PARAMS, TSpec
from grainstress.backends.precision import Precision

# 32-bit registers of row state (of a thread's 255) up to which narrow silos run REG by default, per
# precision, and up to which GRAINSTRESS_WARP_SCHEME = reg may force it (see the module docstring).
# float64 takes 256: 64 columns (256 words, so some spill) ran REG at 186-192 G/s against SWEEP's 40
# (H100, eighth session, benchmarks/RESULTS.md §0); float32 beyond 128 words (W > 64) is unmeasured.
MAX_REGISTERS = {"float32": 128, "float64": 256}
FORCED_MAX_REGISTERS = 256


def fits(precision: str, width: int, response: bool, limit: int = None) -> bool:
    """W columns x 2 components (x 2 channels with a response) fit in ``limit`` (:data:`MAX_REGISTERS` of
    the precision) 32-bit registers, two per float64 value."""
    words = Precision(precision).words_per_draw
    return width * 2 * (2 if response else 1) * words <= (MAX_REGISTERS[precision] if limit is None else limit)


def vector_type(spec: TSpec):
    return wp.types.vector(length=spec.width, dtype=REAL[spec.precision])


@lru_cache(maxsize=None)
def row_function(spec: TSpec):
    """``ft, fx, gt, gx, acc, calls = row(ft, fx, gt, gx, b, r, t, mu, hd, rd, pd, nf, prm, ...)``.

    ft, fx, gt, gx: (W,) row t of the loaded and response channels (gt, gx unused without a
    response); returns row t+1, the row's observer sums and the number of Philox calls made.
    """
    real, W = REAL[spec.precision], spec.width
    Params = PARAMS[spec.precision]
    VW = vector_type(spec)
    pc = parent_pieces(spec)
    V6, parent, child, start, ring, phases = pc.V6, pc.parent, pc.child, pc.start, pc.ring, pc.phases
    observe_row = row_observer(spec)
    BV, sums = pc.BV, pc.sums
    every_row = spec.profile or spec.response or spec.fields
    periodic, resp, has_band = spec.periodic, spec.response, bool(spec.band)

    @wp.func
    def row(ft: VW, fx: VW, gt: VW, gx: VW, b: int, r: wp.uint32, t: int, mu0: wp.float64, hd: int, rd: int,
            pd: int, nf: int, prm: Params, counts: C3, sxz: I3, rbuf: F3, rsbuf: F3, pbuf: F3, fbuf: F4):
        xt = VW(ft)
        xx = VW(fx)
        yt = VW(gt)
        yx = VW(gx)
        acc, calls, m, mp, cblk, pblk, crow = start(t, prm)
        if wp.static(has_band):
            m, calls = phases(m, prm, r, crow, calls)       # the row's band phases (.band), once
        # ring: legs of parents P-2 and P-1 (a*: loaded, b*: response); s*: parent 0's
        a2, a1, b2, b1, s0, sg0 = ring()
        # i = P + 1: parents P = -1..W
        for i in range(wp.static(W + 2)):
            L = V6()
            Lg = V6()
            # parent P is read unless it is absent (open sides) or parent 0 again (periodic, P = W)
            if wp.static((1 <= i <= W) or (periodic and i == 0)):
                gtv = real(0.0)
                gxv = real(0.0)
                if wp.static(resp):
                    gtv = yt[wp.static((i - 1) % W)]
                    gxv = yx[wp.static((i - 1) % W)]
                bs = BV()
                if wp.static(has_band):
                    bs = sums(m, wp.static((i - 1) % W))    # no cache: the row lives in registers
                L, Lg, m, mp, cblk, pblk, calls, acc = parent(wp.static((i - 1) % W), wp.static(1 <= i <= W),
                                                              xt[wp.static((i - 1) % W)], xx[wp.static((i - 1) % W)],
                                                              gtv, gxv, r, t, crow, bs, m, mp, cblk, pblk, calls,
                                                              acc, prm)
                if wp.static(periodic and i == 1):
                    s0 = L
                    sg0 = Lg
            R = L
            Rg = Lg
            if wp.static(periodic and i == W + 1):
                R = s0
                Rg = sg0
            if wp.static(i >= 2):
                # child P-1 = i-2, in place: parents up to P have been read
                ct, cx, ht, hx = child(wp.static(i - 2), t, a2, a1, R, b2, b1, Rg, prm)
                xt[wp.static(i - 2)] = ct
                xx[wp.static(i - 2)] = cx
                if wp.static(resp):
                    yt[wp.static(i - 2)] = ht
                    yx[wp.static(i - 2)] = hx
            a2 = a1
            a1 = L
            if wp.static(resp):
                b2 = b1
                b1 = Lg
        # the observers after the emission, children in increasing column as the emission completes them
        # (the same sums, bit for bit): no per-site branch in the unrolled emission, and with nothing
        # observed on every row, one test per row instead of W
        if wp.static(every_row) or hd >= 0 or pd >= 0:
            acc = observe_row(acc, xt, xx, yt, yx, b, t + 1, mu0, hd, rd, pd, nf, prm, counts, sxz, rbuf, rsbuf,
                              pbuf, fbuf)
        return xt, xx, yt, yx, acc, calls

    return row


@lru_cache(maxsize=None)
def row_observer(spec: TSpec):
    """``acc = observe_row(acc, ft, fx, gt, gx, b, t, mu, hd, rd, pd, nf, prm, ...)``: the site observers
    (:func:`.tensorial_site.observer`) of columns 0..W-1 of a finished row, in that order."""
    W = spec.width
    Params = PARAMS[spec.precision]
    VW = vector_type(spec)
    AV = acc_type(spec)
    observe = observer(spec)

    @wp.func
    def observe_row(acc: AV, ft: VW, fx: VW, gt: VW, gx: VW, b: int, t: int, mu0: wp.float64, hd: int, rd: int,
                    pd: int, nf: int, prm: Params, counts: C3, sxz: I3, rbuf: F3, rsbuf: F3, pbuf: F3, fbuf: F4):
        for j in range(wp.static(W)):
            acc = observe(acc, ft[j], fx[j], gt[j], gx[j], j, b, t, mu0, hd, rd, pd, nf, prm, counts, sxz, rbuf,
                          rsbuf, pbuf, fbuf)
        return acc

    return observe_row


@lru_cache(maxsize=None)
def row_io(spec: TSpec):
    """``(load_row(buf, c, par, b) -> (W,) vector, store_row(buf, c, par, b, v))``: component c of a stored row."""
    VW = vector_type(spec)
    A4 = wp.array4d(dtype=REAL[spec.precision])
    load, store = layout(spec)
    W = spec.width

    @wp.func
    def load_row(buf: A4, c: int, par: int, b: int):
        v = VW()
        for j in range(wp.static(W)):
            v[j] = load(buf, c, par, j, b)
        return v

    @wp.func
    def store_row(buf: A4, c: int, par: int, b: int, v: VW):
        for j in range(wp.static(W)):
            store(buf, c, par, j, b, v[j])

    return load_row, store_row


__all__ = ["MAX_REGISTERS", "FORCED_MAX_REGISTERS", "fits", "row_function", "row_io", "vector_type"]
