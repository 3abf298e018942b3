"""The fractions q_0..q_{N-2} of one grain on Warp, per q family (eq. ``liudiscret`` with N legs).

Shared by the 2D q-model (``models/q/warp``) and the 2+1-D one (``models/q3d/warp``).
Exactly :func:`grainstress.models.qfamily.numpy.fractions` of the NumPy reference, one grain at a time:
draw indices, formulae and the order of every sum are the same.  The family
is a closure constant, so only its own branch is compiled.  The last leg is
not here: it takes the remainder (:func:`amounts`).
"""

from functools import lru_cache

import warp as wp

from grainstress.models.qfamily.plan import QFamily
from grainstress.backends.warp import philox
from grainstress.backends.warp.prims import F, REAL


@lru_cache(maxsize=None)
def fractions(fam: QFamily, precision: str, draws: int, d0: int, Params):
    """``q = fractions(m, s, prm)`` for column s of a block whose Philox words are ``m``.

    ``draws`` is the number of word rows in ``m`` (the top family's draws);
    ``d0`` the first draw of this (sub)family (2 for the base of ``arching``);
    ``Params`` the model's Warp struct type of ``prm``, which has the family's numbers
    ``qfix``, ``lam``, ``base``, ``inv_gamma`` and ``p_arch``.
    """
    Fp, real, N, name = F[precision], REAL[precision], fam.legs, fam.name
    QV = wp.types.vector(length=N - 1, dtype=real)
    EV = wp.types.vector(length=N, dtype=real)
    WM = philox.words_type(draws)
    u = philox.uniform(precision, draws)
    simplex = name in ("uniform", "bounded") and N == 2
    spacings = fam.spacings
    weights = name in ("uniform", "bounded", "power") and not simplex and not spacings
    SV = wp.types.vector(length=max(N - 1, 1), dtype=real)
    base = fractions(fam.base, precision, draws, d0 + 2, Params) if name == "arching" else None

    @wp.func
    def q_of(m: WM, s: int, prm: Params):
        q = QV()
        # the bounded family's mix λ·s + (1-λ)/N of a flat simplex point s (λ = 1, no floor otherwise)
        lam = real(1.0)
        bas = real(0.0)
        if wp.static(name == "bounded"):
            lam = prm.lam
            bas = prm.base
        if wp.static(name == "fixed"):
            for k in range(wp.static(N - 1)):
                q[k] = prm.qfix
        if wp.static(simplex):
            # N = 2, flat q: one draw, q_0 = u
            q[0] = Fp.uniform2_fraction(u(m, d0, s))
            if wp.static(name == "bounded"):
                q[0] = Fp.leg_fraction(q[0], real(1.0), lam, bas)
        if wp.static(spacings):
            # N - 1 uniforms sorted by a compare-exchange network (min/max return their operands: the
            # sorted values are the NumPy reference's np.sort), then their gaps
            v = SV()
            for k in range(wp.static(N - 1)):
                v[k] = u(m, d0 + k, s)
            for i in range(wp.static(N - 2)):
                for k in range(wp.static(N - 2 - i)):
                    lo = wp.min(v[k], v[k + 1])
                    v[k + 1] = wp.max(v[k], v[k + 1])
                    v[k] = lo
            q[0] = Fp.leg_fraction(v[0], real(1.0), lam, bas)
            for k in range(1, wp.static(N - 1)):
                q[k] = Fp.leg_fraction(Fp.spacing(v[k], v[k - 1]), real(1.0), lam, bas)
        if wp.static(weights):
            e = EV()
            if wp.static(name == "power"):
                # in logs, rescaled by the largest weight (formulae.qsplit: no 0/0 for small γ)
                for k in range(wp.static(N)):
                    e[k] = Fp.leg_log_weight_power(u(m, d0 + k, s), prm.inv_gamma)
                top = e[0]
                for k in range(1, wp.static(N)):
                    top = wp.max(top, e[k])
                for k in range(wp.static(N)):
                    e[k] = Fp.leg_weight_shifted(e[k], top)
            else:
                for k in range(wp.static(N)):
                    e[k] = Fp.leg_weight_uniform(u(m, d0 + k, s))
            tot = e[0]
            for k in range(1, wp.static(N)):
                tot = tot + e[k]
            inv = real(1.0) / tot
            for k in range(wp.static(N - 1)):
                q[k] = Fp.leg_fraction(e[k], inv, lam, bas)
        if wp.static(name == "binary"):
            leg = Fp.binary_leg(u(m, d0, s), N)
            for k in range(wp.static(N - 1)):
                q[k] = Fp.binary_fraction(k, leg)
        if wp.static(name == "arching"):
            a = Fp.arches(u(m, d0, s), prm.p_arch)
            leg = Fp.binary_leg(u(m, d0 + 1, s), N)
            qb = wp.static(base)(m, s, prm)
            for k in range(wp.static(N - 1)):
                q[k] = wp.where(a, Fp.binary_fraction(k, leg), qb[k])
        return q

    return q_of


@lru_cache(maxsize=None)
def amounts(legs: int, precision: str):
    """``T = amounts(q, w)``: T_k = q_k·w for k < N-1, and the last leg takes the remainder."""
    Fp, real, N = F[precision], REAL[precision], legs
    QV = wp.types.vector(length=N - 1, dtype=real)
    TV = wp.types.vector(length=N, dtype=real)

    @wp.func
    def split(q: QV, w: real):
        T = TV()
        T[0] = Fp.leg_amount(q[0], w)
        emitted = T[0]
        for k in range(1, wp.static(N - 1)):
            T[k] = Fp.leg_amount(q[k], w)
            emitted = emitted + T[k]
        T[N - 1] = Fp.last_leg_amount(w, emitted)
        return T

    return split
