"""Temporal tiles for wide silos (scheme ``TILE``): a strip of columns and T rows per launch, in registers.

One thread per (realisation, strip of S columns), as in ``ROWS``, but each
launch advances T rows instead of one.  The thread loads a *window* of
V = hL + S + hR columns of row t (its strip plus halos), emits T rows in
registers, and stores its own S columns of row t + T.  The halos cover
the light cone of the strip: child j of row t+1 has its parents in
[j - offset(N-1, t), j - offset(0, t)] (:func:`lattice.leg_offset`), so
each row the valid part of the window loses offset(N-1, t) columns on the
left and -offset(0, t) on the right; after T rows it still holds the strip
when hL and hR are these sums (rounded up to whole Philox blocks).  Halo
grains are computed by both neighbouring threads, with the same counter-based
Philox draws, so they agree, and only the owner observes a site.  Memory
traffic falls from 2 values per site and row (``ROWS``) to (V + S)/(S·T),
and launches from one per row to one per T rows.

Each row is ``whole_row``/:mod:`.register`'s emission over the window:
parents in increasing column, one Philox call per block of K, the ring of
the last N parents' legs, a child written in place when its last parent is
split (offset(0, t) <= 0).  Children whose parents fall outside the window
are garbage, but only outside the valid part, which the strip never
reaches.  Open sides: columns outside [0, W) hold nothing (no grain, no
draw) and legs into them are the outflow, counted by the owner of the
parent.  Per-strip partial sums are written per row exactly as ``ROWS``
writes them (the owned children in increasing column), so ``TILE`` and
``ROWS`` give the same bits for the same strip width.

A launch covers an odd number of rows, so that it reads row t from one
parity buffer and writes row t + T to the other (a thread must not
overwrite columns that a neighbour is still reading as its halo).
"""

from dataclasses import dataclass
from functools import lru_cache

import warp as wp

from grainstress.formulae import lattice
from grainstress.models.q.warp import site
from grainstress.models.q.warp import strip
from grainstress.backends.warp.prims import C3, F3, F4, REAL
from grainstress.models.q.warp.spec import PARAMS, Spec
from grainstress.backends.precision import Precision

ROWS_PER_LAUNCH = 15     # T (odd); fewer when the halos would exceed half the strip (large N)
# registers per thread for the window(s): V values per channel (two 32-bit words per float64)
MAX_WINDOW_WORDS = 160


@dataclass(frozen=True)
class Geometry:
    S: int      # strip (owned columns)
    T: int      # rows per launch (odd)
    hL: int     # left halo
    hR: int     # right halo

    @property
    def V(self) -> int:
        return self.hL + self.S + self.hR


def _halos(N: int, T: int, K: int) -> tuple[int, int]:
    """(hL, hR): the light cone of T rows from either start parity, rounded up to Philox blocks."""
    hl = max(sum(lattice.leg_offset(N - 1, N, p + k) for k in range(T)) for p in (0, 1))
    hr = max(sum(-lattice.leg_offset(0, N, p + k) for k in range(T)) for p in (0, 1))
    return -(-hl // K) * K, -(-hr // K) * K


def geometry(precision: str, width: int, legs: int, response: bool, strip_cols: int,
             rows: int = 0) -> Geometry | None:
    """The tile of a plan, or None when ``TILE`` cannot run it (then ``ROWS`` does).

    Needs whole strips and whole Philox blocks (W % S == 0, S % K == 0), so that
    every window starts on a block and a periodic wrap never splits one.  ``rows``: at most this many
    rows per launch (odd; 0: ``ROWS_PER_LAUNCH``).  Fewer rows mean smaller halos (less of each row
    computed twice) and more launches; the sums, hence the bits, are the same for any T.
    """
    K = Precision(precision).columns_per_call
    S = strip_cols
    if S % K or width % S or width < 2 * S:
        return None
    T = rows or ROWS_PER_LAUNCH
    if T % 2 == 0:
        raise ValueError(f"TILE rows per launch: must be odd (both row parities in every launch), got {T}")
    while T > 1 and sum(_halos(legs, T, K)) > S // 2:
        T -= 2
    hL, hR = _halos(legs, T, K)
    g = Geometry(S, T, hL, hR)
    words = g.V * (2 if response else 1) * Precision(precision).words_per_draw
    return g if words <= MAX_WINDOW_WORDS else None


def geometry_of(spec: Spec) -> Geometry:
    """The tile of a TILE spec."""
    g = geometry(spec.precision, spec.width, spec.legs, spec.response, spec.strip, spec.tile_rows)
    assert g is not None, "TILE spec without a tile geometry"
    return g


def window_type(spec: Spec):
    return wp.types.vector(length=geometry_of(spec).V, dtype=REAL[spec.precision])


@lru_cache(maxsize=None)
def row_function(spec: Spec, parity: int):
    """``x, xg, acc, calls = row(x, xg, b, r, t, j0, mu, xs, hd, rd, nf, prm, counts, rbuf, fbuf)``.

    x, xg: (V,) windows of row t (loaded channel, response channel), window
    index i at global column j0 + i (j0 = s·S - hL; wrapped mod W with
    periodic sides); returns the windows of row t+1, the observer sums of the
    strip's S children (``site.acc_type`` slots) and the Philox calls made.
    """
    real, N, W, K, D = REAL[spec.precision], spec.legs, spec.width, spec.K, spec.draws
    periodic, resp, outf = spec.periodic, spec.response, spec.outflow
    geo = geometry_of(spec)
    V, S, hL = geo.V, geo.S, geo.hL
    Params = PARAMS[spec.precision]
    AV = site.acc_type(spec)
    VV = window_type(spec)
    pc = strip.parent_pieces(spec)
    RM, TV, push, gather, load_words, WM = pc.RM, pc.TV, pc.push, pc.gather, pc.load_words, pc.WM
    q_of, split, lost = pc.q_of, pc.split, pc.lost
    observe_strip = strip_observer(spec)
    every_row = spec.profile or spec.response or spec.fields
    off0 = lattice.leg_offset(0, N, parity)
    NB = V // K

    @wp.func
    def row(x: VV, xg: VV, b: int, r: wp.uint32, t: int, j0: int, mu: wp.float64, xs: wp.float64,
            hd: int, rd: int, nf: int, prm: Params, counts: C3, rbuf: F3, fbuf: F4):
        y = VV(x)
        yg = VV(xg)
        body = prm.wg
        acc = AV()
        R = RM()
        Rg = RM()
        m = WM()
        calls = int(0)
        for c in range(wp.static(NB)):
            jb = j0 + c * K                      # first global column of the block
            inside = True
            if wp.static(periodic):
                jb = strip.fmod(jb, W)
            else:
                inside = jb >= 0 and jb < W      # blocks never straddle a side (W % K == 0)
            if wp.static(D > 0):
                if inside:
                    m = load_words(prm.seed, r, jb // K, t, 0)
                    calls += D
            for s in range(wp.static(K)):
                T = TV()
                Tg = TV()
                if inside:
                    q = q_of(m, s, prm)
                    T = split(q, y[wp.static(c * K + s)])
                    if wp.static(resp):
                        Tg = split(q, yg[wp.static(c * K + s)])
                    if wp.static(outf and hL <= c * K + s < hL + S and site.may_lose(N, S, c * K + s - hL)):
                        acc = lost(acc, T, jb + s, t, True, True)
                R = push(R, T)
                if wp.static(resp):
                    Rg = push(Rg, Tg)
                if wp.static(c * K + s + off0 >= 0):
                    cw = gather(R, body)
                    cg = real(0.0)
                    if wp.static(resp):
                        cg = gather(Rg, real(0.0))
                    if wp.static(not periodic):
                        jc = j0 + wp.static(c * K + s + off0)
                        if jc < 0 or jc >= W:        # no grain beyond an open side
                            cw = real(0.0)
                            cg = real(0.0)
                    y[wp.static(c * K + s + off0)] = cw
                    if wp.static(resp):
                        yg[wp.static(c * K + s + off0)] = cg
        # the owner's observers after the emission, its S children in increasing column as the emission
        # completes them (the same sums, bit for bit); only on histogram rows when nothing else is observed
        if wp.static(every_row) or hd >= 0:
            acc = observe_strip(acc, y, yg, b, t + 1, j0, mu, xs, hd, rd, nf, prm, counts, rbuf, fbuf)
        return y, yg, acc, calls

    return row


@lru_cache(maxsize=None)
def strip_observer(spec: Spec):
    """``acc = observe_strip(acc, y, yg, b, t, j0, mu, xs, hd, rd, nf, prm, counts, rbuf, fbuf)``: the site
    observers (:func:`site.observer`) of the strip's S children of a finished row (window indices hL..hL+S-1,
    global column j0 + i), in increasing column.  Apart from the emission, so that it has no per-site branch."""
    geo = geometry_of(spec)
    S, hL, W, periodic = geo.S, geo.hL, spec.width, spec.periodic
    Params = PARAMS[spec.precision]
    AV = site.acc_type(spec)
    VV = window_type(spec)
    observe = site.observer(spec)

    @wp.func
    def observe_strip(acc: AV, y: VV, yg: VV, b: int, t: int, j0: int, mu: wp.float64, xs: wp.float64, hd: int,
                      rd: int, nf: int, prm: Params, counts: C3, rbuf: F3, fbuf: F4):
        for i in range(wp.static(hL), wp.static(hL + S)):
            j = j0 + i
            if wp.static(periodic):
                j = strip.fmod(j, W)
            acc = observe(acc, y[i], yg[i], j, b, t, mu, xs, hd, rd, nf, prm, counts, rbuf, fbuf)
        return acc

    return observe_strip


@lru_cache(maxsize=None)
def window_io(spec: Spec):
    """``(load_window(w, par, b, j0) -> (V,), store_strip(w, par, b, j0, x))`` on the ROWS layout."""
    geo = geometry_of(spec)
    V, S, hL, W = geo.V, geo.S, geo.hL, spec.width
    real = REAL[spec.precision]
    VV = window_type(spec)
    A3 = wp.array3d(dtype=real)
    load, store = site.layout(spec)
    periodic = spec.periodic

    @wp.func
    def load_window(w: A3, par: int, b: int, j0: int):
        x = VV()
        for i in range(wp.static(V)):
            j = j0 + i
            if wp.static(periodic):
                x[i] = load(w, par, strip.fmod(j, W), b)
            else:
                if j >= 0 and j < W:
                    x[i] = load(w, par, j, b)
        return x

    @wp.func
    def store_strip(w: A3, par: int, b: int, j0: int, x: VV):
        for i in range(wp.static(S)):
            store(w, par, j0 + hL + i, b, x[wp.static(hL + i)])

    return load_window, store_strip


__all__ = ["Geometry", "ROWS_PER_LAUNCH", "geometry", "geometry_of", "row_function", "window_io", "window_type"]
