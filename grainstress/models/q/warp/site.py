"""Per-site pieces shared by every kernel: the state layout and the observers.

State layout (``w`` and, with a response, ``g``; float32 or float64):

* ``SWEEP``: shape (2, width, batch), ``[parity][column][realisation]``:
  neighbouring threads (realisations) touch neighbouring addresses;
* ``ROWS`` and ``TILE``: shape (2, batch, nstrips·strip), column j of strip s = j // strip
  stored at (j % strip)·nstrips + s, so that neighbouring threads (strips)
  touch neighbouring addresses whatever the batch.

Row t lives in parity t % 2 (double buffering: a row is read from one
buffer while the next is written to the other).

Observers of one site (exactly what ``backends/numpy/observe.py`` measures,
in float64): shifted sums of w - <w>_d for the profile, the histogram bin of
u = w/<w>_d (an integer atomic: counts are exact and order-free) and shifted
sums of u - 1, the response g at the response depths and its centroid sum
Σ g·x, the full fields.  The accumulator type, its shared sums and the row
writer (``row_writer``, re-exported here) are :mod:`.accumulator`'s.
"""

from functools import lru_cache

import warp as wp

from grainstress.backends.warp.accumulator import acc_type, field_keeper, hist_counter, pair_adder, row_writer
from grainstress.backends.warp.prims import O, REAL, F
from grainstress.formulae import lattice
from grainstress.models.q.warp.spec import PARAMS, Spec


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
    CX = sl.get("CX", 0)
    profile = pair_adder(AV, sl.get("S1", 0), sl.get("S2", 0))
    count = hist_counter(AV, O.hist_bin, sl.get("HS1", 0), sl.get("HS2", 0))
    keep = field_keeper(real, spec.response)

    @wp.func
    def observe(acc: AV, wv: real, gv: real, j: int, b: int, t: int, mu: wp.float64, xs: wp.float64,
                hd: int, rd: int, nf: int, prm: Params, counts: wp.array3d(dtype=wp.int64),
                resp: wp.array3d(dtype=wp.float64), fields: wp.array4d(dtype=wp.float64)):
        w64 = wp.float64(wv)
        if wp.static(spec.profile):
            acc = profile(acc, w64 - mu)
        if wp.static(spec.hist):
            if hd >= 0:
                acc = count(acc, w64, mu, b, hd, prm.bpu, prm.bins, counts)
        if wp.static(spec.response):
            g64 = wp.float64(gv)
            x = O.centred_x(j, xs, prm.source, W, prm.periodic)
            acc[CX] = acc[CX] + g64 * x
            if rd >= 0:
                resp[rd, j, b] = g64
        if wp.static(spec.fields):
            keep(fields, b, nf, t, j, w64, gv)
        return acc

    return observe


def may_lose(N: int, W: int, p: int) -> bool:
    """Whether a leg of the parent in column p of a row of W columns can leave an open side, in either row
    parity (:func:`lattice.leg_offset`).  Only the few parents next to a side can: the register schemes call
    the outflow counter for those alone (the counter's own tests stay, so a strip away from the sides adds
    nothing, and the sums are the same adds in the same order).  In a TILE strip, W is the strip's S columns
    and p the owned column's index in it: the first strip meets the left side, the last the right."""
    lo = min(lattice.leg_offset(0, N, t) for t in (0, 1))
    hi = max(lattice.leg_offset(N - 1, N, t) for t in (0, 1))
    return p + lo < 0 or p + hi >= W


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


__all__ = ["acc_type", "layout", "may_lose", "observer", "outflow", "row_writer"]
