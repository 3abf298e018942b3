"""The q family of every grain on Taichi: fractions q_0..q_{N-2} from its uniform draws.

Shared by the 2D q-model (``models/q/taichi``) and the 2+1-D one (``models/q3d/taichi``).
Mirrors :func:`grainstress.models.qfamily.numpy.fractions` of the NumPy reference draw for draw and
operation for operation (eq. ``liudiscret`` with N legs; the last leg takes
the remainder, see :func:`grainstress.formulae.qsplit.last_leg_amount`):

* ``uniform``/``bounded``, N = 2: q_0 = u (one draw), λ-mixed for bounded;
* ``uniform``/``bounded``, N >= 3, ``power``: e_k from u_k, normalised (``sampler = "spacings"``: the
  gaps of the N - 1 sorted u_k instead);
* ``binary``: one draw picks the leg that carries everything;
* ``fixed``: q = 1/N, no draw;
* ``arching``: draw 0 decides, draw 1 is the binary leg, draws 2.. feed the base.

The family is a plan constant: only its branch is compiled.
"""

import taichi as ti

from grainstress.models.qfamily.plan import QFamily
from grainstress.backends.taichi.prims import physics, real_type


def make_fractions(fam: QFamily, precision: str):
    """``ti.func(u) -> Vector(N - 1)``; u is the grain's Vector of uniforms (draw d at u[d])."""
    return _fractions(fam, 0, physics(precision), real_type(precision))


def _fractions(fam: QFamily, d0: int, F, real):
    N, name = fam.legs, fam.name
    if name == "arching":
        base = _fractions(fam.base, d0 + 2, F, real)
        p_arch = fam.p_arch

        @ti.func
        def arching(u):
            a = F.arches(u[d0], real(p_arch))
            leg = F.binary_leg(u[d0 + 1], N)
            qb = base(u)
            q = ti.Vector.zero(real, N - 1)
            for k in ti.static(range(N - 1)):
                q[k] = ti.select(a, F.binary_fraction(k, leg), qb[k])
            return q
        return arching

    if name == "fixed":
        @ti.func
        def fixed(u):
            q = ti.Vector.zero(real, N - 1)
            for k in ti.static(range(N - 1)):
                q[k] = real(1.0 / N)
            return q
        return fixed

    if name == "binary":
        @ti.func
        def binary(u):
            leg = F.binary_leg(u[d0], N)
            q = ti.Vector.zero(real, N - 1)
            for k in ti.static(range(N - 1)):
                q[k] = F.binary_fraction(k, leg)
            return q
        return binary

    bounded = name == "bounded"
    lam = fam.lam if bounded else 1.0
    base_q = fam.base_fraction if bounded else 0.0
    if name in ("uniform", "bounded") and N == 2:
        @ti.func
        def two_legs(u):
            q = ti.Vector.zero(real, 1)
            q[0] = F.uniform2_fraction(u[d0])
            if ti.static(bounded):
                q[0] = F.leg_fraction(q[0], real(1.0), real(lam), real(base_q))
            return q
        return two_legs

    if fam.spacings:
        @ti.func
        def spacings(u):
            # N - 1 uniforms sorted by a compare-exchange network (the NumPy reference's np.sort), then
            # their gaps; the last leg takes the remainder
            v = ti.Vector.zero(real, N - 1)
            for k in ti.static(range(N - 1)):
                v[k] = u[d0 + k]
            for i in ti.static(range(N - 2)):
                for k in ti.static(range(N - 2 - i)):
                    lo = ti.min(v[k], v[k + 1])
                    v[k + 1] = ti.max(v[k], v[k + 1])
                    v[k] = lo
            q = ti.Vector.zero(real, N - 1)
            q[0] = F.leg_fraction(v[0], real(1.0), real(lam), real(base_q))
            for k in ti.static(range(1, N - 1)):
                q[k] = F.leg_fraction(F.spacing(v[k], v[k - 1]), real(1.0), real(lam), real(base_q))
            return q
        return spacings

    if name not in ("uniform", "bounded", "power"):  # pragma: no cover - validated by the scene
        raise ValueError(name)
    power = name == "power"
    inv_gamma = fam.inv_gamma

    @ti.func
    def normalised(u):
        e = ti.Vector.zero(real, N)
        if ti.static(power):
            # in logs, rescaled by the largest weight (formulae.qsplit: no 0/0 for small γ)
            for k in ti.static(range(N)):
                e[k] = F.leg_log_weight_power(u[d0 + k], real(inv_gamma))
            top = e[0]
            for k in ti.static(range(1, N)):
                top = ti.max(top, e[k])
            for k in ti.static(range(N)):
                e[k] = F.leg_weight_shifted(e[k], top)
        else:
            for k in ti.static(range(N)):
                e[k] = F.leg_weight_uniform(u[d0 + k])
        s = e[0]
        for k in ti.static(range(1, N)):
            s = s + e[k]
        inv = real(1.0) / s
        q = ti.Vector.zero(real, N - 1)
        for k in ti.static(range(N - 1)):
            q[k] = F.leg_fraction(e[k], inv, real(lam), real(base_q))
        return q
    return normalised
