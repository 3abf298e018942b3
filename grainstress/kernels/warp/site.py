"""Per-site pieces shared by every kernel: the state layout and the observers.

State layout (``w`` and, with a response, ``g``; float32 or float64):

* ``SWEEP``: shape (2, width, batch), ``[parity][column][realisation]``:
  neighbouring threads (realisations) touch neighbouring addresses;
* ``ROWS`` and ``TILE``: shape (2, batch, nstrips·strip), column j of strip s = j // strip
  stored at (j % strip)·nstrips + s, so that neighbouring threads (strips)
  touch neighbouring addresses whatever the batch.

Row t lives in parity t % 2 (double buffering: a row is read from one
buffer while the next is written to the other).

Observers of one site (exactly what ``kernels/numpy/observe.py`` measures,
in float64): shifted sums of w - <w>_d for the profile, the histogram bin of
u = w/<w>_d (an integer atomic: counts are exact and order-free) and shifted
sums of u - 1, the response g at the response depths and its centroid sum
Σ g·x, the full fields.
"""

from functools import lru_cache

import warp as wp

from ...observables.moments import GRANULE
from .prims import O, REAL, F
from .spec import PARAMS, Spec


def acc_type(spec: Spec):
    return wp.types.vector(length=spec.slots["n"], dtype=wp.float64)


@lru_cache(maxsize=None)
def layout(spec: Spec):
    """``(load(buf, par, j, b), store(buf, par, j, b, v))`` for the spec's state layout."""
    real = REAL[spec.precision]
    A3 = wp.array3d(dtype=real)
    SW, NS = spec.strip, spec.nstrips
    if spec.strips:
        @wp.func
        def load(buf: A3, par: int, j: int, b: int):
            return buf[par, b, (j % SW) * NS + j // SW]

        @wp.func
        def store(buf: A3, par: int, j: int, b: int, v: real):
            buf[par, b, (j % SW) * NS + j // SW] = v
    else:
        @wp.func
        def load(buf: A3, par: int, j: int, b: int):
            return buf[par, j, b]

        @wp.func
        def store(buf: A3, par: int, j: int, b: int, v: real):
            buf[par, j, b] = v
    return load, store


@lru_cache(maxsize=None)
def observer(spec: Spec):
    """``acc = observe(acc, w, g, j, b, t, mu, xs, hd, rd, nf, prm, counts, resp, fields)``.

    t: the row of the site; mu = <w>_d (nominal); xs the row's stagger
    (``lattice.row_shift``); hd/rd its histogram/response depth index or -1;
    nf the number of realisations of the batch whose fields are stored.
    """
    real, AV, W = REAL[spec.precision], acc_type(spec), spec.width
    Params = PARAMS[spec.precision]
    sl = spec.slots
    S1, S2, CX = sl.get("S1", 0), sl.get("S2", 0), sl.get("CX", 0)
    HS1, HS2 = sl.get("HS1", 0), sl.get("HS2", 0)

    @wp.func
    def observe(acc: AV, wv: real, gv: real, j: int, b: int, t: int, mu: wp.float64, xs: wp.float64,
                hd: int, rd: int, nf: int, prm: Params, counts: wp.array3d(dtype=wp.int64),
                resp: wp.array3d(dtype=wp.float64), fields: wp.array4d(dtype=wp.float64)):
        w64 = wp.float64(wv)
        if wp.static(spec.profile):
            dd = w64 - mu
            acc[S1] = acc[S1] + dd
            acc[S2] = acc[S2] + dd * dd
        if wp.static(spec.hist):
            if hd >= 0:
                u = w64 / mu
                k = O.hist_bin(u, prm.bpu, prm.bins)
                wp.atomic_add(counts, b // GRANULE, hd, k + 1, wp.int64(1))
                du = u - wp.float64(1.0)
                acc[HS1] = acc[HS1] + du
                acc[HS2] = acc[HS2] + du * du
        if wp.static(spec.response):
            g64 = wp.float64(gv)
            x = O.centred_x(j, xs, prm.source, W, prm.periodic)
            acc[CX] = acc[CX] + g64 * x
            if rd >= 0:
                resp[rd, j, b] = g64
        if wp.static(spec.fields):
            if b < nf:
                fields[b, 0, t, j] = w64
                if wp.static(spec.response):
                    fields[b, 1, t, j] = wp.float64(gv)
        return acc

    return observe


@lru_cache(maxsize=None)
def row_writer(spec: Spec):
    """``write(acc, rows, tl, b, s, hub, hd)``: store one row's per-thread sums.

    rows: (chunk rows, row slots, batch, strips); hub: (histogram depths, 2, batch, strips).
    """
    AV = acc_type(spec)
    sl = spec.slots
    n_row, HS1, HS2 = sl["n_row"], sl.get("HS1", 0), sl.get("HS2", 0)

    @wp.func
    def write(acc: AV, rows: wp.array4d(dtype=wp.float64), tl: int, b: int, s: int,
              hub: wp.array4d(dtype=wp.float64), hd: int):
        for a in range(wp.static(n_row)):
            rows[tl, a, b, s] = acc[a]
        if wp.static(spec.hist):
            if hd >= 0:
                hub[hd, 0, b, s] = acc[HS1]
                hub[hd, 1, b, s] = acc[HS2]

    return write


@lru_cache(maxsize=None)
def outflow(spec: Spec):
    """``acc = lost(acc, T, p, t)``: legs of parent p (row t) that leave the open sides."""
    real, AV, N, W = REAL[spec.precision], acc_type(spec), spec.legs, spec.width
    TV = wp.types.vector(length=N, dtype=real)
    Fp = F[spec.precision]
    sl = spec.slots
    LL, LR = sl.get("LL", 0), sl.get("LR", 0)

    @wp.func
    def lost(acc: AV, T: TV, p: int, t: int, left: bool, right: bool):
        for k in range(wp.static(N)):
            jj = p + Fp.leg_offset(k, N, t)
            if left and jj < 0:
                acc[LL] = acc[LL] + wp.float64(T[k])
            if right and jj >= W:
                acc[LR] = acc[LR] + wp.float64(T[k])
        return acc

    return lost
