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

from ...models.qmodel import QPlan
from ...observables.moments import GRANULE
from .spec import TILE, Spec

nd = ti.types.ndarray


@ti.func
def chan(na, ma, m2a, nb, mb, m2b):
    """Merge (na, ma, m2a) with (nb, mb, m2b); returns the merged (mean, M2)."""
    mean = mb
    m2 = m2b
    if na > 0:
        n = na + nb
        delta = mb - ma
        mean = ma + delta * (nb / n)
        m2 = m2a + m2b + delta * delta * (na * nb / n)
    return mean, m2


@ti.func
def granule_range(g, nb):
    r_a = g * GRANULE
    return r_a, ti.min(r_a + GRANULE, nb)


def make_reduce(plan: QPlan, sp: Spec, ix) -> types.SimpleNamespace:
    W, H, NT = sp.W, sp.H, sp.NT
    profile, response, outflow = plan.profile, plan.response, plan.outflow
    C_PROF, C_CX, C_OUT = sp.C_PROF, sp.C_CX, sp.C_OUT
    A_PROF, A_CEN, A_OUT = sp.A_PROF, sp.A_CEN, sp.A_OUT
    NHD, NCD, NRD = len(sp.hist_slots), len(sp.corr_slots), len(sp.resp_slots) + len(sp.pres_slots)
    L = plan.corr_max_lag
    periodic = plan.periodic

    @ti.func
    def tile_width(tl):
        return ti.f64(ti.min(TILE, W - tl * TILE))

    @ti.func
    def welford(PR: ti.template(), r_a, r_b, tt, c):
        """Moments over realisations of PR[b, tt, 0, c]."""
        n = ti.f64(0.0)
        m = ti.f64(0.0)
        m2 = ti.f64(0.0)
        for b in range(r_a, r_b):
            x = PR[ix.ix4(b, tt, 0, c)]
            m, m2 = chan(n, m, m2, 1.0, x, 0.0)
            n += 1.0
        return m, m2

    @ti.kernel
    def reduce_rows(PR: nd(dtype=ti.f64, ndim=4), AD: nd(dtype=ti.f64, ndim=3),
                    nb: ti.i32, t0: ti.i32, nrows: ti.i32):
        """Merge the partials of rows t0 .. t0 + nrows - 1 into AD."""
        for g, tt in ti.ndrange((nb + GRANULE - 1) // GRANULE, nrows):
            t = t0 + tt
            r_a, r_b = granule_range(g, nb)
            if ti.static(profile):
                n = ti.f64(0.0)
                m = ti.f64(0.0)
                m2 = ti.f64(0.0)
                for b in range(r_a, r_b):
                    for tl in range(NT):
                        nt = tile_width(tl)
                        m, m2 = chan(n, m, m2, nt, PR[ix.ix4(b, tt, tl, C_PROF)],
                                     PR[ix.ix4(b, tt, tl, C_PROF + 1)])
                        n += nt
                AD[g, t, A_PROF] = m
                AD[g, t, A_PROF + 1] = m2
            if ti.static(response):
                n = ti.f64(0.0)
                m = ti.f64(0.0)
                m2 = ti.f64(0.0)
                mq = ti.f64(0.0)
                m2q = ti.f64(0.0)
                for b in range(r_a, r_b):
                    cx = ti.f64(0.0)
                    for tl in range(NT):
                        cx += PR[ix.ix4(b, tt, tl, C_CX)]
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

    @ti.kernel
    def finish(PH: nd(dtype=ti.f64, ndim=4), PC: nd(dtype=ti.f64, ndim=4), RS: nd(dtype=ti.f64, ndim=3),
               AH: nd(dtype=ti.f64, ndim=3), AC: nd(dtype=ti.f64, ndim=4), AR: nd(dtype=ti.f64, ndim=4),
               nb: ti.i32):
        """Merge the partials kept at the requested depths (histogram, correlation, response)."""
        if ti.static(NHD > 0):
            for g, jh in ti.ndrange((nb + GRANULE - 1) // GRANULE, NHD):
                r_a, r_b = granule_range(g, nb)
                n = ti.f64(0.0)
                m = ti.f64(0.0)
                m2 = ti.f64(0.0)
                for b in range(r_a, r_b):
                    for tl in range(NT):
                        nt = tile_width(tl)
                        m, m2 = chan(n, m, m2, nt, PH[ix.ix4(b, jh, tl, 0)], PH[ix.ix4(b, jh, tl, 1)])
                        n += nt
                AH[g, jh, 0] = m
                AH[g, jh, 1] = m2
        if ti.static(NCD > 0):
            for g, jc, x in ti.ndrange((nb + GRANULE - 1) // GRANULE, NCD, L + 2):
                r_a, r_b = granule_range(g, nb)
                count = ti.cast(W, ti.f64)
                if ti.static(not periodic):
                    if x <= L:
                        count = ti.f64(W - x)
                n = ti.f64(0.0)
                m = ti.f64(0.0)
                m2 = ti.f64(0.0)
                for b in range(r_a, r_b):
                    s = ti.f64(0.0)
                    for tl in range(NT):
                        s += PC[ix.ix4(b, jc, tl, x)]
                    m, m2 = chan(n, m, m2, 1.0, s / count, 0.0)
                    n += 1.0
                AC[g, jc, x, 0] = m
                AC[g, jc, x, 1] = m2
        if ti.static(NRD > 0):
            for g, jr, i in ti.ndrange((nb + GRANULE - 1) // GRANULE, NRD, W):
                r_a, r_b = granule_range(g, nb)
                n = ti.f64(0.0)
                m = ti.f64(0.0)
                m2 = ti.f64(0.0)
                for b in range(r_a, r_b):
                    m, m2 = chan(n, m, m2, 1.0, RS[ix.ix3(b, jr, i)], 0.0)
                    n += 1.0
                AR[g, jr, i, 0] = m
                AR[g, jr, i, 1] = m2

    return types.SimpleNamespace(reduce_rows=reduce_rows, finish=finish)
