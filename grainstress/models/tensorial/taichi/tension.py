"""The no-tension rules of the tensorial models as one ``ti.func`` (``plan.no_tension`` != "").

The rule of :mod:`grainstress.models.tensorial.formulae.emission` (``tension_side``,
``outside_cone`` / ``rests_on_one``, ``kept_t``, ``kept_x``, ``reopened``) applied to one
parent's outer legs, in the NumPy reference's operations and order
(:meth:`grainstress.models.tensorial.numpy.TKernel.emit_rule`).  The decisions come from the
loaded channel's legs and serve the response channel too (its tangent response).  Without a
rule nothing here is compiled: :func:`.physics._legs` calls it under ``ti.static``.

Vectors (forces in grain weights): ``outer`` = (F, F_x, T_t(+1), T_t(-1), T_x(+1), T_x(-1)) of one
parent and channel, before the rule; the result is the six legs in :mod:`.physics` order
(T_t(+1), T_t(0), T_t(-1), T_x(+1), T_x(0), T_x(-1)), the middle legs the remainders.
"""

import taichi as ti


def tension_rule(F, real, arch: bool):
    """``rule(loaded, outer)``: the legs of ``outer`` after the rule decided on ``loaded`` (both ``outer`` vectors)."""

    @ti.func
    def rule(ld, o):
        side = F.tension_side(ld[2], ld[3])
        full = F.outside_cone(side, ld[2], ld[3], ld[0])
        if ti.static(arch):
            full = F.rests_on_one(side)
        kt = F.kept_t(full, o[0], F.opened_moment(side, o[2], o[3]))
        kx = F.kept_x(full, o[1], o[4], o[5])
        tp = F.reopened(side, real(1.0), kt, o[2])
        tm = F.reopened(side, real(-1.0), kt, o[3])
        xp = F.reopened(side, real(1.0), kx, o[4])
        xm = F.reopened(side, real(-1.0), kx, o[5])
        return ti.Vector([tp, F.emit_rest(o[0], tp, tm), tm, xp, F.emit_rest(o[1], xp, xm), xm])

    return rule
