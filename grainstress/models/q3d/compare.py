"""The 2+1-D q-model's closed forms, compared with a results file (its registry ``compare``).

All exact on the lattice (:mod:`grainstress.theory.layers`; no allowance, the verdict of
:mod:`grainstress.comparison`):

* ``profile`` (periodic sides): <w>(d) = d·w_g + mean overload (the weight is conserved row by row);
* ``response``: <G(x, y, t)> is the fixed-q propagation of the source (eq. ``Q2`` on the lattice, every
  family: <q_k> = 1/N), on periodic or open sides, and so is its radial average;
* ``centroid``: <[x]² + [y]²>(t) of the pair-walk result (families uniform, binary, fixed; periodic
  sides while the response stays within W/4 of its source, three standard deviations of its spread);
* ``correlation``: C(r, t) of the exact second-moment recursion on the periodic layer (same
  families; its r = 0 bin is var(w), whose approach to <w>²/N is the Gamma(N) limit).

The exact results are computed here, so the larger layers skip them (they cost W²·N²·H operations,
or H³ for the centroid).  Error bars: the ``*_sem`` over realisations, with their degrees of freedom.
"""
from __future__ import annotations

import numpy as np

from grainstress.comparison import Comparison, conservation_profile, moments_dof

MAX_WORK = 1 << 27          # W²·N²·H of the lattice recursions computed for a comparison
MAX_CENTROID_DEPTH = 256    # the pair walk costs O(H³)
QQ_FAMILIES = ("uniform", "binary", "fixed")


def comparisons(res) -> list[Comparison]:
    from grainstress.theory.lattice_walks import qq_moments

    ds, plan = res.dataset, res.plan
    fam, N, W, H = plan.family.name, plan.legs, plan.width, plan.height
    out: list[Comparison] = conservation_profile(ds, plan) if plan.periodic else []
    small = W * W * N * N * H <= MAX_WORK
    if "response_xy_mean" in ds and small:
        out += _response(ds, plan)
    if fam in QQ_FAMILIES and plan.periodic:
        qq = qq_moments(fam, N)
        if "centroid_r2_mean" in ds and H <= MAX_CENTROID_DEPTH:
            out += _centroid(ds, plan, qq)
        if "correlation_radial" in ds and small:
            out += _correlation(ds, plan, qq)
    return out


def _response(ds, plan) -> list[Comparison]:
    from grainstress.observables import radial
    from grainstress.theory.layers import mean_response

    src = (plan.response_source, plan.response_source_y)
    depths = [int(d) for d in ds.response_depth.values]
    exact = mean_response(plan.lattice, plan.width, depths, src, plan.periodic)
    dof = moments_dof(ds, "response_xy")
    out = []
    for d in depths:
        g0 = exact[d]
        body = g0 > 1e-4 * g0.max()     # the far tails: a few realisations carry them, not Gaussian
        idx = np.flatnonzero(body.ravel())
        out.append(Comparison(f"response G(x, y, d={d})", "eq. Q2: <G> = fixed-q lattice propagation (Ito)",
                              idx, "grain index j·W + i", ds.response_xy_mean.sel(response_depth=d).values.ravel()[idx],
                              ds.response_xy_sem.sel(response_depth=d).values.ravel()[idx], g0.ravel()[idx],
                              exact=True, dof=dof))
        bins = radial.response_bins(plan.lattice, plan.width, d - 1, src, plan.periodic)
        g0r = radial.radial_mean(g0[None], bins, plan.response_radii)[0]
        keep = g0r > 1e-4 * g0r.max()
        out.append(Comparison(f"radial response G(r, d={d})", "the annulus means of eq. Q2's fixed-q propagation",
                              ds.radius.values[keep], "r (in-layer spacings)",
                              ds.response_radial_mean.sel(response_depth=d).values[keep],
                              ds.response_radial_sem.sel(response_depth=d).values[keep], g0r[keep], exact=True,
                              dof=moments_dof(ds, "response_radial")))
    return out


def _centroid(ds, plan, qq) -> list[Comparison]:
    from grainstress.formulae import lattice3d
    from grainstress.formulae.bind import bind_modules
    from grainstress.theory.layers import centroid_wandering

    L = bind_modules([lattice3d], {"real": np.float64, "select": np.where})
    var = float(L.step_variance_layers(lattice3d.LATTICE_CODES[plan.lattice]))
    t = np.arange(plan.height)
    inside = 3.0 * np.sqrt(var * t) <= plan.width / 4.0          # the response does not wrap
    d = ds.depth.values
    return [Comparison("centroid <[x]^2 + [y]^2>(d)", "pair-walk exact result; ~ ln t in 2+1 D (sec. 2.4)", d[inside],
                       "depth", ds.centroid_r2_mean.values[inside], ds.centroid_r2_sem.values[inside],
                       centroid_wandering(plan.lattice, qq, plan.height)[inside], exact=True,
                       dof=moments_dof(ds, "centroid_r2"))]


def _correlation(ds, plan, qq) -> list[Comparison]:
    from grainstress.theory.layers import radial_covariance, weight_covariance

    ov = plan.overload
    depths = [int(d) for d in ds.corr_depth.values]
    _, K = weight_covariance(plan.lattice, plan.width, plan.height, qq, plan.grain_weight,
                             top_mean=ov.added if ov.kind in ("uniform", "random") else 0.0,
                             top_var=ov.value ** 2 if ov.random else 0.0, keep=depths)
    theory = np.stack([radial_covariance(K[d], plan.lattice, plan.corr_max_lag) for d in depths])
    dof = moments_dof(ds, "corr_radial")
    return [Comparison(f"correlation C(r, d={d})", "exact second-moment recursion of the lattice (r = 0: var(w))",
                       ds.corr_radius.values, "r (in-layer spacings)", ds.correlation_radial.sel(corr_depth=d).values,
                       ds.corr_radial_sem.sel(corr_depth=d).values, theory[i], exact=True, dof=dof)
            for i, d in enumerate(depths)]
