"""The q-model's theory curves for the figures of :mod:`grainstress.plot` (its registry ``curves``).

* ``histogram``: uniform q on N legs, the Gamma law of parameter N, P(u) = N^N u^(N-1) e^(-Nu)/Γ(N)
  (eq. ``exptail`` for N = 2): the deep-silo law; at finite depth the simulation approaches it
  (~1/√d).
* ``response``: the averaged response is the bare lattice kernel G0 (eq. ``Q2``, Itô), exact for
  every q family with ⟨q_k⟩ = 1/N on periodic sides (so not under Edwards' bias); periodic images
  are summed.
* ``pressure``: Edwards' biased sandpile (N = 2, no cap, no overload): the mean profile is the
  lattice form of eq. ``epe`` with V0 and D0 = (1 - V0²)/2 in lattice units a = half a column,
  ρ0 = 1/2 grain per a, edge speed c = pile_c/a (:func:`grainstress.theory.solve_epe`; the noise
  leaves the mean unchanged, Itô again).  Units of the plotted pressure: grain weight per site.
"""
from __future__ import annotations

import numpy as np

from grainstress.theory.curve import Curve


def curves(res, what: str) -> list[Curve]:
    """The q-model curves of observable ``what`` (see the module docstring) for ``res``."""
    maker = {"histogram": _histogram, "response": _response, "pressure": _pressure}.get(what)
    return maker(res) if maker else []


def _histogram(res) -> list[Curve]:
    from grainstress.theory import pstar_pdf

    plan = res.plan
    if plan.family.name != "uniform" or not plan.hist_depths:
        return []
    N = plan.legs
    u = np.linspace(0.0, plan.hist_umax, 401)[1:]
    return [Curve(f"Gamma law, N = {N} (eq. exptail, deep silo)", u, pstar_pdf(u, N))]


def _response(res) -> list[Curve]:
    from grainstress.observables.layout import response_x
    from grainstress.theory import lattice_G0

    plan = res.plan
    if not plan.response or not plan.periodic or plan.bias_v0:
        return []
    N, W = plan.legs, plan.width
    out = []
    for d in plan.response_depths:
        t = int(d) - 1
        x = np.sort(response_x(plan, int(d)))
        images = int(np.ceil(t * (N - 1) / 2.0 / W)) + 1     # the kernel wraps round a narrow silo
        g = sum(lattice_G0(N, t, x + k * W) for k in range(-images, images + 1))
        out.append(Curve("bare lattice kernel G0 (eq. Q2, Itô)", x, g, depth=int(d)))
    return out


def _pressure(res) -> list[Curve]:
    from grainstress.theory import solve_epe

    plan = res.plan
    a = (plan.legs - 1) / 2.0                     # columns per lattice unit a
    c = plan.pile_c / a if a else 0.0             # edge speed in a per row
    V0 = plan.bias_v0
    if (plan.legs != 2 or not plan.pile_c or plan.pile_cap or not plan.pressure_depths
            or not 0.0 < V0 < c or plan.overload.kind != "none"):
        return []
    t = np.array([float(d - 1) for d in plan.pressure_depths])
    ok = t > 0
    D0 = (1.0 - V0 ** 2) / 2.0
    sol = solve_epe(t[ok], V0, D0, c=c, rho0=0.5, n_cells=1600)
    out = []
    for i, d in enumerate(np.asarray(plan.pressure_depths)[ok]):
        xa = np.concatenate([-sol.x[i][::-1], sol.x[i]])           # the half pile, mirrored
        w = np.concatenate([sol.w[i][::-1], sol.w[i]])
        out.append(Curve(f"eq. epe, V0 = {V0:g}, D0 = {D0:.3g} a²/row", xa * a, 2.0 * plan.grain_weight * w,
                         depth=int(d)))
    return out
