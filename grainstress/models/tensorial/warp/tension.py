"""The no-tension rules of the tensorial models as one Warp function (``spec.no_tension`` != "").

The rule of :mod:`grainstress.models.tensorial.formulae.emission` (``tension_side``,
``outside_cone`` / ``rests_on_one``, ``kept_t``, ``kept_x``, ``reopened``) applied to one
parent's legs, in the NumPy reference's operations and order
(:meth:`grainstress.models.tensorial.numpy.TKernel.emit_rule`): the decisions come from the
loaded channel's legs and serve the response channel too (its tangent response).  Legs are
the ``V6`` of :mod:`.emit`: (T_t(+1), T_t(-1), T_t(0), T_x(+1), T_x(-1), T_x(0)), forces in
grain weights.  Without a rule nothing here is compiled: :mod:`.emit` calls it under
``wp.static(spec.no_tension)``.
"""

from functools import lru_cache

import warp as wp

from grainstress.backends.warp.prims import REAL
from grainstress.models.tensorial.warp.spec import TF, TSpec


@lru_cache(maxsize=None)
def tension_rule(spec: TSpec, V6):
    """``rule(L, Lg, ft, fx, gt, gx) -> (L, Lg)``: a parent's legs (loaded L, response Lg) after the rule."""
    real, Fp = REAL[spec.precision], TF[spec.precision]
    arch, resp = spec.no_tension == "arch", spec.response

    @wp.func
    def reopen(side: real, full: bool, f: real, fx: real, L: V6):
        kt = Fp.kept_t(full, f, Fp.opened_moment(side, L[0], L[1]))
        kx = Fp.kept_x(full, fx, L[3], L[4])
        tp = Fp.reopened(side, real(1.0), kt, L[0])
        tm = Fp.reopened(side, real(-1.0), kt, L[1])
        xp = Fp.reopened(side, real(1.0), kx, L[3])
        xm = Fp.reopened(side, real(-1.0), kx, L[4])
        return V6(tp, tm, Fp.emit_rest(f, tp, tm), xp, xm, Fp.emit_rest(fx, xp, xm))

    @wp.func
    def rule(L: V6, Lg: V6, ft: real, fx: real, gt: real, gx: real):
        side = Fp.tension_side(L[0], L[1])
        full = Fp.outside_cone(side, L[0], L[1], ft)
        if wp.static(arch):
            full = Fp.rests_on_one(side)
        out_g = Lg
        if wp.static(resp):
            out_g = reopen(side, full, gt, gx, Lg)
        return reopen(side, full, ft, fx, L), out_g

    return rule
