"""The register-resident row of narrow silos (scheme ``REG``).

One thread per realisation, as in ``SWEEP``, but the row lives in registers:
the W columns of w (and of the response g) are a local ``wp.vec`` of length
W, every column index is a compile-time constant (all loops unrolled with
``wp.static``), so the compiler keeps the vector in registers and a row
costs no memory traffic at all.  The state is read from the
[parity][column][realisation] buffers at the start of a chunk of rows and
written back at its end (the correlation kernel and the next chunk read it
there), so the buffers, the observers and the reductions are those of
``SWEEP``.

The emission is :func:`strip.row_emitters`' ``whole_row`` with the memory
replaced by the vector: parents are visited in increasing column order in
Philox blocks of K, the amounts T_k of the last N parents are kept in the
ring R, and child j = P(j) + offset(0, t) is written in place as soon as
its last parent P(j) is split.  In place is safe because offset(0, t) <= 0
for every N and parity, so a child never overwrites a parent not yet read;
the N-1 children that wrap round periodic sides are completed at the end
from the ring saved after parent N-2, exactly as ``whole_row`` does.  The
arithmetic, its order and the Philox counters are those of the NumPy
reference (``models/q/numpy.py``), site by site.

The leg offsets depend on the row's parity for even N (figure ``liufig``), so
there is one row function per parity, each with constant offsets; odd N has
one (its offsets are parity-free), and so has even N with periodic sides when
``spec.one_body`` is set: the child of each parent is then one of two
constant columns, written by two selects on t % 2 (half the unrolled code).

The site observers are not called inside the emission: they run afterwards
over the finished row, in the order its children were completed
(:func:`completion_order`, so every float64 sum is the reference's, bit for
bit), and only on histogram rows when nothing is observed on every row.  The
emission is then one straight-line block per row, with no per-site branch.
"""

from functools import lru_cache

import warp as wp

from grainstress.formulae import lattice
from grainstress.models.q.warp import site
from grainstress.models.q.warp import strip
from grainstress.backends.contract import REGISTER_ROW_VALUES
from grainstress.backends.warp.prims import C3, F3, F4, REAL
from grainstress.models.q.warp.spec import PARAMS, Spec

# Widest silo run with rows in registers, per precision (backends.contract.REGISTER_ROW_VALUES); wider
# silos are run by SWEEP.  Measured on an H100 (benchmarks/RESULTS.md), 131072 x 64 x 1024: float32 REG
# 233 G/s against SWEEP 223; float64 REG 135 against SWEEP 161.
MAX_WIDTH = REGISTER_ROW_VALUES


def fits(precision: str, width: int, response: bool) -> bool:
    """The row (and the response row) of this width fits in registers."""
    return width * (2 if response else 1) <= MAX_WIDTH[precision]


def vector_type(spec: Spec):
    return wp.types.vector(length=spec.width, dtype=REAL[spec.precision])


def row_functions(spec: Spec):
    """``(row0, row1)``: the row functions for even and odd t; one function serves both when the
    offsets do not depend on the parity (odd N) or when ``spec.one_body`` picks the child at run time."""
    if spec.legs % 2 or spec.one_body:
        one = row_function(spec, None)
        return one, one
    return row_function(spec, 0), row_function(spec, 1)


@lru_cache(maxsize=None)
def row_function(spec: Spec, parity):
    """``v, vg, acc, calls = row(v, vg, b, r, t, mu, xs, hd, rd, nf, prm, counts, rbuf, fbuf)``.

    v, vg: (W,) rows t of the loaded and response channels (vg unused
    without a response); returns rows t+1, the row's observer sums (the
    ``site.acc_type`` slots) and the number of Philox calls made.  ``t`` must
    have the parity this function was built for; ``parity = None``: any t
    (odd N, whose offsets do not depend on it, or ``spec.one_body``: even N
    with periodic sides, where the child of parent P is P + offset(0, t) with
    offset(0, t) one of two constants, written by two selects on t % 2).
    """
    real, N, W, K, D = REAL[spec.precision], spec.legs, spec.width, spec.K, spec.draws
    NBLK, periodic, resp, outf = spec.nblk, spec.periodic, spec.response, spec.outflow
    Params = PARAMS[spec.precision]
    AV = site.acc_type(spec)
    VW = vector_type(spec)
    pc = strip.parent_pieces(spec)
    RM, TV, push, gather, load_words, WM = pc.RM, pc.TV, pc.push, pc.gather, pc.load_words, pc.WM
    q_of, split, lost = pc.q_of, pc.split, pc.lost
    runtime = parity is None and N % 2 == 0
    assert not runtime or periodic, "a run-time parity needs periodic sides (open sides: two functions)"
    off0 = lattice.leg_offset(0, N, parity or 0)
    off1 = lattice.leg_offset(0, N, 1)          # the odd rows' offset (used when runtime)
    PS = min(N - 2, W - 1)          # the parent after which the periodic ring is saved
    observe0 = row_observer(spec, completion_order(spec, parity or 0))
    observe1 = row_observer(spec, completion_order(spec, 1)) if runtime else observe0
    every_row = spec.profile or spec.response or spec.fields

    @wp.func
    def put(x: VW, j0: int, j1: int, odd: bool, v: real):
        """x[j0] = v on even rows, x[j1] = v on odd rows (j0, j1 constants after inlining)."""
        if wp.static(runtime):
            x[j0] = wp.where(odd, x[j0], v)
            x[j1] = wp.where(odd, v, x[j1])
        else:
            x[j0] = v
        return x

    @wp.func
    def row(v: VW, vg: VW, b: int, r: wp.uint32, t: int, mu: wp.float64, xs: wp.float64,
            hd: int, rd: int, nf: int, prm: Params, counts: C3, rbuf: F3, fbuf: F4):
        x = VW(v)
        xg = VW(vg)
        body = prm.wg
        acc = AV()
        R = RM()
        Rg = RM()
        S = RM()
        Sg = RM()
        m = WM()
        calls = int(0)
        odd = (t % 2) == 1
        for c in range(wp.static(NBLK)):
            if wp.static(D > 0):
                m = load_words(prm.seed, r, c, t, 0)
                calls += D
            for s in range(wp.static(K)):
                if wp.static(c * K + s < W):
                    q = q_of(m, s, prm)
                    T = split(q, x[wp.static(c * K + s)])
                    R = push(R, T)
                    if wp.static(resp):
                        Rg = push(Rg, split(q, xg[wp.static(c * K + s)]))
                    if wp.static(outf and site.may_lose(N, W, c * K + s)):
                        acc = lost(acc, T, wp.static(c * K + s), t, True, True)
                    if wp.static(periodic and c * K + s == PS):
                        S = R
                        Sg = Rg
                    if wp.static((periodic and c * K + s >= N - 1) or (not periodic and c * K + s + off0 >= 0)):
                        x = put(x, wp.static((c * K + s + off0) % W), wp.static((c * K + s + off1) % W), odd,
                                gather(R, body))
                        if wp.static(resp):
                            xg = put(xg, wp.static((c * K + s + off0) % W), wp.static((c * K + s + off1) % W),
                                     odd, gather(Rg, real(0.0)))
        # the N-1 virtual parents W..W+N-2: parents 0..N-2 again (periodic) or missing (open)
        for i in range(wp.static(N - 1)):
            T = TV()
            Tg = TV()
            if wp.static(periodic):
                T = S[wp.static(PS - i % W)]
                Tg = Sg[wp.static(PS - i % W)]
            R = push(R, T)
            if wp.static(resp):
                Rg = push(Rg, Tg)
            if wp.static((periodic and W + i >= N - 1) or (not periodic and W + i + off0 < W)):
                x = put(x, wp.static((W + i + off0) % W), wp.static((W + i + off1) % W), odd, gather(R, body))
                if wp.static(resp):
                    xg = put(xg, wp.static((W + i + off0) % W), wp.static((W + i + off1) % W), odd,
                             gather(Rg, real(0.0)))
        # the observers, after the emission and in the order its children were completed (so every sum
        # is the reference's, bit for bit); with nothing observed on every row, only on histogram rows
        if wp.static(every_row) or hd >= 0:
            if wp.static(runtime) and odd:      # the odd rows' completion order (one body only)
                acc = observe1(acc, x, xg, b, t + 1, mu, xs, hd, rd, nf, prm, counts, rbuf, fbuf)
            else:
                acc = observe0(acc, x, xg, b, t + 1, mu, xs, hd, rd, nf, prm, counts, rbuf, fbuf)
        return x, xg, acc, calls

    return row


def completion_order(spec: Spec, parity: int) -> tuple:
    """The columns of row t+1 in the order :func:`row_function` completes them (t of this parity)."""
    N, W, off0 = spec.legs, spec.width, lattice.leg_offset(0, spec.legs, parity)
    parents = [p for p in range(W) if (spec.periodic and p >= N - 1) or (not spec.periodic and p + off0 >= 0)]
    parents += [W + i for i in range(N - 1)
                if (spec.periodic and W + i >= N - 1) or (not spec.periodic and W + i + off0 < W)]
    return tuple((p + off0) % W for p in parents)


@lru_cache(maxsize=None)
def row_observer(spec: Spec, order: tuple):
    """``acc = observe_row(acc, v, vg, b, t, mu, xs, hd, rd, nf, prm, counts, rbuf, fbuf)``: the site
    observers (:func:`site.observer`) of every column of a finished row, in the given column order.

    Kept apart from the emission so that the unrolled emission has no per-site branch: with only
    a histogram observed, the row pays one test of hd, not W.
    """
    Params = PARAMS[spec.precision]
    AV = site.acc_type(spec)
    VW = vector_type(spec)
    observe = site.observer(spec)

    @wp.func
    def observe_row(acc: AV, v: VW, vg: VW, b: int, t: int, mu: wp.float64, xs: wp.float64, hd: int, rd: int,
                    nf: int, prm: Params, counts: C3, rbuf: F3, fbuf: F4):
        for n in range(wp.static(len(order))):
            acc = observe(acc, v[wp.static(order[n])], vg[wp.static(order[n])], wp.static(order[n]), b, t, mu,
                          xs, hd, rd, nf, prm, counts, rbuf, fbuf)
        return acc

    return observe_row


@lru_cache(maxsize=None)
def row_io(spec: Spec):
    """``(load_row(w, par, b) -> (W,) vector, store_row(w, par, b, v))`` on the SWEEP layout."""
    VW = vector_type(spec)
    A3 = wp.array3d(dtype=REAL[spec.precision])
    W = spec.width

    @wp.func
    def load_row(w: A3, par: int, b: int):
        v = VW()
        for j in range(wp.static(W)):
            v[j] = w[par, j, b]
        return v

    @wp.func
    def store_row(w: A3, par: int, b: int, v: VW):
        for j in range(wp.static(W)):
            w[par, j, b] = v[j]

    return load_row, store_row


__all__ = ["MAX_WIDTH", "completion_order", "fits", "row_function", "row_functions", "row_io", "row_observer",
           "vector_type"]
