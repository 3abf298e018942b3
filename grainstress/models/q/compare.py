"""The q-model's closed forms of the theory, compared with a results file (its registry ``compare``).

Exact on the lattice (no allowance; the verdict of :mod:`grainstress.comparison`):

* ``profile`` (periodic sides): <w>(d) = d·w_g + mean overload (a sandpile: its grains so far),
  the weight being conserved row by row (:func:`grainstress.comparison.conservation_profile`);
* ``response``: the averaged response is the bare lattice kernel G0 (eq. ``Q2``, Itô) for every
  q family (all have <q_k> = 1/N); on periodic sides without bias it is propagated here from the
  lattice geometry alone, otherwise (walls, Edwards' bias) it is the averaged equation below;
* the **averaged equation**: the q's of a row are drawn independently of the weights they split,
  so <w> obeys the lattice of the mean q's (1/N, or (1 ± V0 sign x)/2 under Edwards' bias) with the
  mean overload, exactly; it is run on the NumPy reference at fixed q (one realisation, float64)
  and gives the mean ``profile`` under walls (Janssen-like saturation with absorbing or open sides),
  the mean ``outflow`` carried by the walls and the mean ``pressure`` profile of a sandpile;
* ``centroid2``: <[x]²>(t) of the exact pair-walk result (:mod:`grainstress.theory.lattice_walks`;
  families uniform, binary, fixed, while the cone does not wrap round the silo).

Asymptotic (with their allowances): P(u) against the Gamma law of eq. ``exptail`` with its
finite-depth correction and against the bounded-q mean field, and the biased sandpile against
eq. ``epe`` (:mod:`grainstress.models.q.compare_laws`).

Error bars: ``*_sem`` over realisations (response, centroid, outflow and pressure are per
realisation); the mean profile under walls is pooled over the correlated sites of a row, so its
error bar is the bound √(pooled var/R) >= the standard error of the row mean (Cauchy-Schwarz:
var(Σ_i w_i/W) <= (mean_i sd_i)² <= pooled variance).
"""
from __future__ import annotations

import dataclasses

import numpy as np

from grainstress.comparison import Comparison, conservation_profile, moments_dof, reference_state


def comparisons(res) -> list[Comparison]:
    from grainstress.models.q import compare_laws

    ds, plan = res.dataset, res.plan
    out: list[Comparison] = conservation_profile(ds, plan) if plan.periodic else []
    mean = None
    if not plan.periodic or plan.bias_v0 or plan.pressure_depths:
        mean = _mean_lattice(plan)
    if "response_mean" in ds:
        out += _response(ds, plan, mean)
    if "centroid2_mean" in ds:
        out += _centroid(ds, plan)
    if mean is not None:
        out += _walls_and_pile(ds, plan, mean)
    out += compare_laws.comparisons(res)
    return out


def _mean_lattice(plan) -> dict:
    """Statistics of the averaged equation: the plan at fixed mean q's (float64, one realisation)."""
    from grainstress.models.q.numpy import QKernel

    ov = plan.overload
    mean_plan = dataclasses.replace(   # the plan's own value types: family, precision, overload
        plan, family=type(plan.family)("fixed", plan.legs), bias_noise=0.0,
        precision=type(plan.precision)("float64"), overload=type(ov)("uniform", ov.mean) if ov.random else ov,
        hist_depths=(), corr_depths=(), response_samples=0, fields=False)
    return reference_state(QKernel(mean_plan))


def _periodic_G0(plan, depth: int) -> np.ndarray:
    """Fixed-q propagation of a unit source on the periodic lattice (the bare kernel), by column."""
    from grainstress.formulae.lattice import leg_offset

    N = plan.legs
    g = np.zeros(plan.width)
    g[plan.response_source] = 1.0
    for t in range(depth - 1):
        g = sum(np.roll(g / N, leg_offset(k, N, t)) for k in range(N))
    return g


def _response(ds, plan, mean) -> list[Comparison]:
    from grainstress.observables.layout import response_x

    out = []
    exact_here = plan.periodic and not plan.bias_v0
    dof = moments_dof(ds, "response")
    for j, dep in enumerate(ds.response_depth.values):
        g = _periodic_G0(plan, int(dep)) if exact_here else mean["response"].mean[j]
        x = response_x(plan, int(dep))
        # far tails where G0 < 1e-4 max G0: a handful of realisations carry them, so their
        # standard error is not Gaussian; compare the body of the kernel
        order = np.argsort(x)
        order = order[g[order] > 1e-4 * g.max()]
        label = "eq. Q2: <G> = bare lattice G0 (Ito)" if exact_here else \
            "eq. Q2 (Ito): <G> = response of the mean-q lattice" + (" (Edwards' bias)" if plan.bias_v0 else "")
        out.append(Comparison(f"response G(x, d={dep})", label, x[order], "x (columns)",
                              ds.response_mean.sel(response_depth=dep).values[order],
                              ds.response_sem.sel(response_depth=dep).values[order], g[order],
                              exact=True, dof=dof))
    return out


def _centroid(ds, plan) -> list[Comparison]:
    from grainstress.theory.lattice_walks import centroid_variance, qq_moments

    fam, N, H = plan.family.name, plan.legs, plan.height
    # the pair walk lives on the infinite lattice: the cone (N-1)t/2 must stay inside half the width
    if not plan.periodic or plan.bias_v0 or fam not in ("uniform", "binary", "fixed") \
            or (N - 1) * (H - 1) / 2.0 >= plan.width / 2.0:
        return []
    return [Comparison("centroid <[x]^2>(d)", "pair-walk exact result; -> t^(1/2) (sec. 2.4)",
                       ds.depth.values, "depth", ds.centroid2_mean.values, ds.centroid2_sem.values,
                       centroid_variance(N, qq_moments(fam, N), H), exact=True, dof=moments_dof(ds, "centroid2"))]


def _saturation(plan, w: np.ndarray) -> str:
    """The saturation length of a mean profile under absorbing walls, from the decay of its increments
    over the last third of the silo (the slowest lattice mode), beside Janssen-like W²/(π² D0)."""
    from grainstress.formulae.lattice import step_variance

    inc = np.diff(w)[-max(len(w) // 3, 2):]
    if plan.boundary == "reflecting" or not (inc > 0).all() or inc[-1] >= inc[0]:
        return ""
    lam = -1.0 / np.mean(np.diff(np.log(inc)))
    janssen = plan.width ** 2 / (np.pi ** 2 * step_variance(plan.legs) / 2.0)
    return f"; saturates over {lam:.0f} rows (W^2/(pi^2 D0) = {janssen:.0f}; sec. 2.5)"


def _walls_and_pile(ds, plan, mean) -> list[Comparison]:
    """Mean profile (walls), outflow and pressure against the averaged equation (exact)."""
    out = []
    sides = {"absorbing": "absorbing walls", "open": "open sides", "reflecting": "reflecting walls"}
    if "profile_mean" in ds and not plan.periodic:
        bound = ds.profile_sem.values * np.sqrt(plan.width)     # >= sem of the row mean (module docstring)
        out.append(Comparison(f"profile <w>(d), {sides[plan.boundary]}",
                              "averaged equation (Ito): mean-q lattice" + _saturation(plan, mean["profile"].mean),
                              ds.depth.values, "depth",
                              ds.profile_mean.values, bound, mean["profile"].mean, exact=True,
                              dof=moments_dof(ds, "profile") // plan.width,
                              err_source="bound sqrt(pooled variance / R) on the row mean's error"))
    if "outflow_mean" in ds:
        for s, side in enumerate(("left", "right")):
            out.append(Comparison(f"outflow, {side} side", "averaged equation (Ito): mean-q lattice",
                                  ds.outflow_depth.values, "depth of the parents",
                                  ds.outflow_mean.values[:, s], ds.outflow_sem.values[:, s],
                                  mean["outflow"].mean[:, s], exact=True, dof=moments_dof(ds, "outflow")))
    if "pressure_mean" in ds:
        for j, dep in enumerate(ds.pressure_depth.values):
            out.append(Comparison(f"pressure w(x), d={dep}", "averaged equation (Ito): mean-q lattice"
                                  + (" with Edwards' bias" if plan.bias_v0 else ""),
                                  ds.x.values, "column", ds.pressure_mean.sel(pressure_depth=dep).values,
                                  ds.pressure_sem.sel(pressure_depth=dep).values, mean["pressure"].mean[j],
                                  exact=True, dof=moments_dof(ds, "pressure")))
    return out
