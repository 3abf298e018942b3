"""Per-site pieces of the tensorial kernels: state layout, uniforms, coefficients, observers.

Coefficients (:func:`coef_value`): the uniform, gaussian and angle laws read their draws' words of the
grain's block; the band law its row's phases (:mod:`.band`).

State layout, per channel (loaded ``f``; response ``g``), with ``coalesced``
(the GPU layouts): ``SWEEP`` shape (2, 2, width, batch) =
[component t|x][parity][column][realisation], so that neighbouring threads
touch neighbouring addresses; ``ROWS`` shape (2, 2, batch, nstrips·strip),
column j of strip s at (j % strip)·nstrips + s.  Without (the CPU, where Warp
runs the threads one after the other): shape (2, 2, batch, width),
[component][parity][realisation][column], so that one thread walks
contiguous memory.  Row t lives in parity t % 2.

The observer measures, site by site and in float64, exactly what
``models/tensorial/numpy_observe.py`` does (the accumulator slots are listed in
:mod:`.tensorial_spec`); histogram counts are integer atomics (exact, order-free).
The accumulator type, its shared sums and the row writer are :mod:`.accumulator`'s.
"""

from functools import lru_cache

import warp as wp

from grainstress.backends.warp import philox
from grainstress.backends.warp.accumulator import acc_type, field_keeper, hist_counter, pair_adder
from grainstress.backends.warp.prims import C3, F3, F4, I3, REAL
from grainstress.models.tensorial.warp import band
from grainstress.models.tensorial.warp.spec import PARAMS, ROWS, TF, TSpec


def layout(spec: TSpec):
    real = REAL[spec.precision]
    A4 = wp.array4d(dtype=real)
    SW, NS = spec.strip, spec.nstrips
    if not spec.coalesced:
        @wp.func
        def load(buf: A4, c: int, par: int, j: int, b: int):
            return buf[c, par, b, j]

        @wp.func
        def store(buf: A4, c: int, par: int, j: int, b: int, v: real):
            buf[c, par, b, j] = v
    elif spec.scheme == ROWS:
        @wp.func
        def load(buf: A4, c: int, par: int, j: int, b: int):
            return buf[c, par, b, (j % SW) * NS + j // SW]

        @wp.func
        def store(buf: A4, c: int, par: int, j: int, b: int, v: real):
            buf[c, par, b, (j % SW) * NS + j // SW] = v
    else:
        @wp.func
        def load(buf: A4, c: int, par: int, j: int, b: int):
            return buf[c, par, j, b]

        @wp.func
        def store(buf: A4, c: int, par: int, j: int, b: int, v: real):
            buf[c, par, j, b] = v
    return load, store


def uniform(precision: str, nd: int):
    """``(WM, u)``: the words matrix of nd draw positions and ``u(m, i, s)``, the uniform of draw
    position i for column s of the block whose words are m: the q-model's (:mod:`.philox`)."""
    return philox.words_type(nd), philox.uniform(precision, nd)


def coef_value(spec: TSpec, k: int, WM, u):
    """``c(m, s, j, bs, prm)``: coefficient k (0 η, 1 η', 2 μ, 3 μ') of the grain in column j (exactly
    ``TKernel._coef``).

    A band noise reads its mode sum from ``bs`` (:func:`.band.sums_type`: the parent's sums of every band
    noise, computed or cached by the caller); the other laws read word s of their draw's row of ``m``."""
    c, Fp, real = spec.coefs[k], TF[spec.precision], REAL[spec.precision]
    Params = PARAMS[spec.precision]
    d0 = c.draws[0] if c.draws else 0
    d1 = c.draws[1] if len(c.draws) > 1 else 0
    band_law = c.kind == "random" and c.law == "band"
    modes = float(spec.band[d0][1]) if band_law else 0.0
    BV = band.sums_type(spec)

    @wp.func
    def value(m: WM, s: int, j: int, bs: BV, prm: Params):
        v = prm.cmean[k]
        if wp.static(c.kind == "side"):
            v = Fp.coefficient(real(0.0), prm.cmean[k], Fp.side_sign(j, prm.ccentre[k]))
        if wp.static(c.kind == "random"):
            if wp.static(c.law == "uniform"):
                z = Fp.noise_uniform(u(m, d0, s), prm.csigma[k])
            elif wp.static(c.law == "gaussian"):
                z = Fp.noise_gaussian(u(m, d0, s), u(m, d1, s), prm.csigma[k], prm.czmax[k])
            elif wp.static(c.law == "band"):
                z = Fp.noise_band(bs[d0], prm.csigma[k], real(modes))
            else:
                z = Fp.noise_angle(u(m, d0, s), prm.csigma[k])
            v = Fp.coefficient(prm.cmean[k], prm.cscale[k], z)
        return v

    return value


@lru_cache(maxsize=None)
def observer(spec: TSpec):
    """``acc = observe(acc, ft, fx, gt, gx, j, b, t, mu, hd, rd, pd, nf, prm, counts, sxz, rbuf, rsbuf, pbuf, fbuf)``.

    Exactly what ``models/tensorial/numpy_observe.py`` measures, site by site, in float64.
    mu = <σzz>_d (nominal); hd/rd/pd the histogram/response/pressure depth index or -1.
    """
    real, W = REAL[spec.precision], spec.width
    AV = acc_type(spec)
    Params = PARAMS[spec.precision]
    O = TF["float64"]
    sl = spec.slots
    CX = sl.get("CX", 0)
    profile = pair_adder(AV, sl.get("S1", 0), sl.get("S2", 0))
    profile_x = pair_adder(AV, sl.get("X1", 0), sl.get("X2", 0))
    count = hist_counter(AV, O.hist_bin, sl.get("HS1", 0), sl.get("HS2", 0))
    shear = pair_adder(AV, sl.get("VS1", 0), sl.get("VS2", 0))
    keep = field_keeper(real, spec.response)

    @wp.func
    def observe(acc: AV, ft: real, fx: real, gt: real, gx: real, j: int, b: int, t: int, mu: wp.float64,
                hd: int, rd: int, pd: int, nf: int, prm: Params, counts: C3, sxz: I3, rbuf: F3, rsbuf: F3,
                pbuf: F3, fbuf: F4):
        w64 = wp.float64(ft)
        x64 = wp.float64(fx)
        if wp.static(spec.profile):
            acc = profile(acc, w64 - mu)
            acc = profile_x(acc, x64)
        if wp.static(spec.hist):
            if hd >= 0:
                acc = count(acc, w64, mu, b, hd, prm.bpu, prm.bins, counts)
                v = x64 / mu
                kx = O.sxz_bin(v, prm.umax, prm.bpu_x, prm.bins)
                wp.atomic_add(sxz, hd, kx + 1, b, 1)
                acc = shear(acc, v)
        if wp.static(spec.pressure):
            if pd >= 0:
                pbuf[pd, j, b] = w64
        if wp.static(spec.response):
            g64 = wp.float64(gt)
            x = O.centred_x(j, wp.float64(0.0), prm.source, W, prm.periodic)
            acc[CX] = acc[CX] + g64 * x
            if rd >= 0:
                rbuf[rd, j, b] = g64
                rsbuf[rd, j, b] = wp.float64(gx)
        if wp.static(spec.fields):
            keep(fbuf, b, nf, t, j, w64, gt)
        return acc

    return observe
