"""The 2+1-D tensorial model's closed forms, compared with a results file (its registry ``compare``).

All exact on the lattice (:mod:`grainstress.theory.tensorial3d`; no allowance, the verdict of
:mod:`grainstress.comparison`), on periodic layers:

* ``profile``: <σzz>(d) = d·w_g + mean overload (F_t is conserved row by row);
* ``response``: <g_t>(x, y, t) is the propagation of the source with the mean coefficients (Itô: a
  grain's p or η is independent of the forces it acts on), and so is its radial average;
* ``ring``: <S>(t) = <Σ|r|²g_t> = d_t·t + 2(η/tan²ψ)·t(t - 1) at the mean coefficients ((1 - p̄)t² for
  the three-leg model) while t < W/2 (the response has not reached the wrapped half of the layer);
* ``correlation``: C(r, t) of the exact covariance recursion (eq. ``C2vect`` on the lattice, with the
  uniform load's mean in its noise source).

The exact results cost O(W² log W) per row; layers wider than :data:`MAX_WIDTH` skip them.
Error bars: the ``*_sem`` over realisations, with their degrees of freedom.
"""
from __future__ import annotations

import numpy as np

from grainstress.comparison import Comparison, conservation_profile, moments_dof

MAX_WIDTH = 256


def comparisons(res) -> list[Comparison]:
    ds, plan = res.dataset, res.plan
    if not plan.periodic:
        return []
    out: list[Comparison] = conservation_profile(ds, plan)
    if plan.width > MAX_WIDTH:
        return out
    if "response_xy_mean" in ds:
        out += _response(ds, plan)
    if "response_r2_mean" in ds:
        out += _ring(ds, plan)
    if "correlation_radial" in ds:
        out += _correlation(ds, plan)
    return out


def _coefficients(plan) -> dict:
    """The mean coefficients (d_t, d_h, η) of the plan (three-leg: at p̄; random symmetric: η = c0²)."""
    return {"spread_t": plan.spread_t, "spread_h": plan.spread_h, "eta": plan.c0sq}


def _response(ds, plan) -> list[Comparison]:
    from grainstress.observables import radial
    from grainstress.theory.tensorial3d import mean_response

    src = (plan.response_source, plan.response_source_y)
    depths = [int(d) for d in ds.response_depth.values]
    exact = mean_response(plan.lattice, plan.width, depths, src, plan.tan_psi, **_coefficients(plan))
    out = []
    for d in depths:
        g0 = exact[d][0]
        bins = radial.response_bins(plan.lattice, plan.width, d - 1, src, plan.periodic, plan.layer_shift(d - 1))
        g0r = radial.radial_mean(g0[None], bins, plan.response_radii)[0]
        keep = np.abs(g0r) > 1e-4 * np.abs(g0r).max()
        out.append(Comparison(f"radial response g_t(r, d={d})", "the mean coefficients' lattice propagation (Ito)",
                              ds.radius.values[keep], "r (in-layer spacings)",
                              ds.response_radial_mean.sel(response_depth=d).values[keep],
                              ds.response_radial_sem.sel(response_depth=d).values[keep], g0r[keep], exact=True,
                              dof=moments_dof(ds, "response_radial")))
    return out


def _ring(ds, plan) -> list[Comparison]:
    from grainstress.theory.tensorial3d import second_moment

    t = ds.depth.values - 1
    inside = t < plan.width // 2
    c = _coefficients(plan)
    S = second_moment(t, c["spread_t"], c["eta"], plan.tan_psi)
    return [Comparison("ring <sum r^2 g_t>(d)", "S = d_t t + 2(eta/tan^2 psi) t(t - 1): 2(c0 t/tan psi)^2 for three-leg",
                       ds.depth.values[inside], "depth", ds.response_r2_mean.values[inside],
                       ds.response_r2_sem.values[inside], S[inside], exact=True, dof=moments_dof(ds, "response_r2"))]


def _correlation(ds, plan) -> list[Comparison]:
    from grainstress.theory.tensorial3d import covariance, radial_average

    depths = [int(d) for d in ds.corr_depth.values]
    if plan.random_p:
        noise = dict(noise="p", variance=plan.p_value ** 2 / 12.0)
    else:
        noise = dict(noise="v", variance=(plan.eta_amp / np.sqrt(3.0)) ** 2, c0sq=plan.c0sq)
    A0 = plan.overload.value if plan.overload.random else 0.0
    C = covariance(plan.lattice, plan.width, depths, plan.tan_psi, **_coefficients(plan), **noise, A0=A0,
                   means=plan.nominal_means)
    dof = moments_dof(ds, "corr_radial")
    return [Comparison(f"correlation C(r, d={d})", "eq. C2vect on the lattice (exact covariance recursion)",
                       ds.corr_radius.values, "r (in-layer spacings)", ds.correlation_radial.sel(corr_depth=d).values,
                       ds.corr_radial_sem.sel(corr_depth=d).values,
                       radial_average(C[d], plan.lattice, plan.corr_max_lag), exact=True, dof=dof)
            for d in depths]
