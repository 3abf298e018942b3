"""Fixed-order merges over realisations inside a granule, as ``ti.func``: Chan's pairwise update (the
formula of :meth:`grainstress.observables.moments.Moments.merge`) and the Welford sweep over the
realisations of one granule.  No float atomics, so a result depends only on its granule's realisations.
"""
import taichi as ti

from grainstress.observables.moments import GRANULE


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


def over_realisations(sample, weight=1.0, paired=False):
    """``ti.func(P, r_a, r_b, a, c) -> (mean, M2)``: the moments over realisations r_a .. r_b - 1.

    Realisation b contributes, in increasing b, ``(weight, sample(P, b, a, c), 0)`` (a Welford
    update), or with ``paired`` the (weight, mean, M2) ``(weight, sample(P, b, a, c),
    sample(P, b, a, c + 1))`` of its own ``weight`` values.
    """
    @ti.func
    def moments(P: ti.template(), r_a, r_b, a, c):
        n = ti.f64(0.0)
        m = ti.f64(0.0)
        m2 = ti.f64(0.0)
        for b in range(r_a, r_b):
            if ti.static(paired):
                m, m2 = chan(n, m, m2, weight, sample(P, b, a, c), sample(P, b, a, c + 1))
            else:
                m, m2 = chan(n, m, m2, weight, sample(P, b, a, c), 0.0)
            n += weight
        return m, m2

    return moments
