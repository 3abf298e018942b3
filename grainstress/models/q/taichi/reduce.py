"""Per-granule reductions of the partial results, in a fixed order.

A granule is GRANULE = 32 consecutive realisations of the batch (the last
may be short).  One thread per (granule, depth or bin) merges the partials
of its realisations in increasing realisation order, and within a
realisation in increasing tile order, with Chan's pairwise update (the same
formula as :meth:`grainstress.observables.moments.Moments.merge`).  No float
atomics, so the result depends only on the granule's realisations: not on
the batch size, the thread count or the kernel design.

Accumulators (float64, per granule):

* ``AD[g, t, ·]``: profile (mean, M2), centroid and centroid² (mean, M2 each),
  outflow left and right (mean, M2 each), at channels ``Spec.A_*``;
* ``AH[g, jh, ·]``: moments of u at the histogram depths;
* ``AC[g, jc, x, ·]``: moments of a(x) for x = 0..L, and of mean δw at x = L + 1;
* ``AR[g, jr, i, ·]``: moments of g over realisations at the response depths.

Moments over realisations are merges of (1, value, 0), i.e. Welford updates.
"""

import types

import taichi as ti

from grainstress.models.q.plan import QPlan
from grainstress.observables.moments import GRANULE
from grainstress.backends.taichi.buffers import arg_types
from grainstress.backends.taichi.prims import real_type
from grainstress.backends.taichi.layout import TILE
from grainstress.backends.taichi.reduce import chan, granule_range, over_realisations
from grainstress.models.q.taichi.spec import Spec


def make_reduce(plan: QPlan, sp: Spec, ix) -> types.SimpleNamespace:
    """Kernels ``reduce_rows(PR, AD, nb, t0, nrows)`` and ``finish(PH, PC, RS, AH, AC, AR, nb)``."""
    cfg = _reduce_constants(plan, sp, ix)
    mg = _tile_merges(cfg, ix)
    return types.SimpleNamespace(reduce_rows=_reduce_rows(cfg, mg), finish=_finish(cfg, mg))


def _reduce_constants(plan: QPlan, sp: Spec, ix) -> types.SimpleNamespace:
    """The reductions' compile-time constants (channels, depth counts, lag) and the kernels' argument types."""
    W, H, NT = sp.W, sp.H, sp.NT
    profile, response, outflow = plan.profile, plan.response, plan.outflow
    C_PROF, C_CX, C_OUT = sp.C_PROF, sp.C_CX, sp.C_OUT
    A_PROF, A_CEN, A_OUT = sp.A_PROF, sp.A_CEN, sp.A_OUT
    NHD, NCD, NRD = len(sp.hist_slots), len(sp.corr_slots), len(sp.resp_slots) + len(sp.pres_slots)
    L = plan.corr_max_lag
    periodic = plan.periodic
    A = arg_types(real_type(plan.precision), ix.state_ndim)
    return types.SimpleNamespace(
        W=W, H=H, NT=NT, profile=profile, response=response, outflow=outflow, C_PROF=C_PROF, C_CX=C_CX,
        C_OUT=C_OUT, A_PROF=A_PROF, A_CEN=A_CEN, A_OUT=A_OUT, NHD=NHD, NCD=NCD, NRD=NRD, L=L,
        periodic=periodic, A=A)


def _tile_merges(cfg, ix) -> types.SimpleNamespace:
    """The ``ti.func`` that merge a granule's partials: over tiles (``tile_sum``, ``tile_moments``) and
    over realisations (``welford``, ``corr_moments``, ``resp_moments``)."""
    W, NT, L, periodic = cfg.W, cfg.NT, cfg.L, cfg.periodic

    @ti.func
    def tile_width(tl):
        return ti.f64(ti.min(TILE, W - tl * TILE))

    @ti.func
    def tile_sum(P: ti.template(), b, a, c):
        """Σ over the tiles, in increasing order, of P[b, a, tile, c]."""
        s = ti.f64(0.0)
        for tl in range(NT):
            s += P[ix.ix4(b, a, tl, c)]
        return s

    @ti.func
    def tile_moments(P: ti.template(), r_a, r_b, a, c):
        """Moments over the sites of realisations r_a .. r_b - 1 from the tiles' (mean, M2) at P[b, a, tile, c|c+1]."""
        n = ti.f64(0.0)
        m = ti.f64(0.0)
        m2 = ti.f64(0.0)
        for b in range(r_a, r_b):
            for tl in range(NT):
                nt = tile_width(tl)
                m, m2 = chan(n, m, m2, nt, P[ix.ix4(b, a, tl, c)], P[ix.ix4(b, a, tl, c + 1)])
                n += nt
        return m, m2

    @ti.func
    def first_tile(P: ti.template(), b, a, c):
        return P[ix.ix4(b, a, 0, c)]

    @ti.func
    def corr_mean(P: ti.template(), b, jc, x):
        """a(x) (x <= L) or mean δw (x = L + 1) of realisation b: its tile sums over the pair count."""
        count = ti.cast(W, ti.f64)
        if ti.static(not periodic):
            if x <= L:
                count = ti.f64(W - x)
        return tile_sum(P, b, jc, x) / count

    @ti.func
    def at3(P: ti.template(), b, a, c):
        return P[ix.ix3(b, a, c)]

    welford = over_realisations(first_tile)     # moments over realisations of PR[b, tt, 0, c]
    corr_moments = over_realisations(corr_mean)
    resp_moments = over_realisations(at3)
    return types.SimpleNamespace(tile_sum=tile_sum, tile_moments=tile_moments, welford=welford,
                                 corr_moments=corr_moments, resp_moments=resp_moments)


def _reduce_rows(cfg, mg):
    """``reduce_rows``: merge the partials of a chunk of rows into AD (profile, centroid, outflow)."""
    H, profile, response, outflow, A = cfg.H, cfg.profile, cfg.response, cfg.outflow, cfg.A
    C_PROF, C_CX, C_OUT, A_PROF, A_CEN, A_OUT = cfg.C_PROF, cfg.C_CX, cfg.C_OUT, cfg.A_PROF, cfg.A_CEN, cfg.A_OUT
    tile_sum, tile_moments, welford = mg.tile_sum, mg.tile_moments, mg.welford

    @ti.kernel
    def reduce_rows(PR: A.PR, AD: A.AD, nb: ti.i32, t0: ti.i32, nrows: ti.i32):
        """Merge the partials of rows t0 .. t0 + nrows - 1 into AD."""
        for g, tt in ti.ndrange((nb + GRANULE - 1) // GRANULE, nrows):
            t = t0 + tt
            r_a, r_b = granule_range(g, nb)
            if ti.static(profile):
                m, m2 = tile_moments(PR, r_a, r_b, tt, C_PROF)
                AD[g, t, A_PROF] = m
                AD[g, t, A_PROF + 1] = m2
            if ti.static(response):
                n = ti.f64(0.0)
                m = ti.f64(0.0)
                m2 = ti.f64(0.0)
                mq = ti.f64(0.0)
                m2q = ti.f64(0.0)
                for b in range(r_a, r_b):
                    cx = tile_sum(PR, b, tt, C_CX)
                    m, m2 = chan(n, m, m2, 1.0, cx, 0.0)
                    mq, m2q = chan(n, mq, m2q, 1.0, cx * cx, 0.0)
                    n += 1.0
                AD[g, t, A_CEN] = m
                AD[g, t, A_CEN + 1] = m2
                AD[g, t, A_CEN + 2] = mq
                AD[g, t, A_CEN + 3] = m2q
            if ti.static(outflow):
                if t < H - 1:
                    for side in ti.static(range(2)):
                        m, m2 = welford(PR, r_a, r_b, tt, C_OUT + side)
                        AD[g, t, A_OUT + 2 * side] = m
                        AD[g, t, A_OUT + 2 * side + 1] = m2

    return reduce_rows


def _finish(cfg, mg):
    """``finish``: merge the partials kept at the requested depths (histogram, correlation, response)."""
    W, NHD, NCD, NRD, L, A = cfg.W, cfg.NHD, cfg.NCD, cfg.NRD, cfg.L, cfg.A
    tile_moments, corr_moments, resp_moments = mg.tile_moments, mg.corr_moments, mg.resp_moments

    @ti.kernel
    def finish(PH: A.PH, PC: A.PC, RS: A.RS, AH: A.AH, AC: A.AC, AR: A.AR, nb: ti.i32):
        """Merge the partials kept at the requested depths (histogram, correlation, response)."""
        if ti.static(NHD > 0):
            for g, jh in ti.ndrange((nb + GRANULE - 1) // GRANULE, NHD):
                r_a, r_b = granule_range(g, nb)
                m, m2 = tile_moments(PH, r_a, r_b, jh, 0)
                AH[g, jh, 0] = m
                AH[g, jh, 1] = m2
        if ti.static(NCD > 0):
            for g, jc, x in ti.ndrange((nb + GRANULE - 1) // GRANULE, NCD, L + 2):
                r_a, r_b = granule_range(g, nb)
                m, m2 = corr_moments(PC, r_a, r_b, jc, x)
                AC[g, jc, x, 0] = m
                AC[g, jc, x, 1] = m2
        if ti.static(NRD > 0):
            for g, jr, i in ti.ndrange((nb + GRANULE - 1) // GRANULE, NRD, W):
                r_a, r_b = granule_range(g, nb)
                m, m2 = resp_moments(RS, r_a, r_b, jr, i)
                AR[g, jr, i, 0] = m
                AR[g, jr, i, 1] = m2

    return finish
