"""The tensorial models' closed forms of the theory, compared with a results file (registry ``compare``).

Exact on the lattice:

* ``profile`` (periodic sides): <F_t>(d) = d·w_g + mean overload, F_t being conserved row by row
  (:func:`grainstress.comparison.conservation_profile`);
* the **averaged equation**: with the noise redrawn every row (ℓ_t = ``corr_rows`` = 1; the
  three-leg model's p is drawn per grain) a row's coefficients are independent of the forces
  they act on, and the emission rule is linear in each coefficient, so the mean forces obey the
  lattice of the mean coefficients exactly (Itô, as eq. ``Q2``; the paper's remark after
  eq. ``coeff2``: "in the limit ℓ_t → 0, the effect of the randomness completely disappears").
  Run on the NumPy reference with the mean coefficients (float64, one realisation), it gives
  <R>(x,t) and <R_s>(x,t) (eqs. ``R``, ``R'`` on the lattice: the two peaks at ±c0·t of the bare
  cone), the mean profile under open sides, the outflow and a sandpile's pressure;
* the three-leg model's correlation C(x,t) under a zero-mean random overload without gravity
  (eq. ``C2vect`` on the lattice, :func:`grainstress.theory.lattice_disorder.three_leg_correlation`;
  figure ``Cvectfig``): compared with the mean of a(x) = mean_i δF_t(i)δF_t(i+x), whose
  expectation it is.

The peaks (cone speed c_R(t), eq. ``Pa``, and widths) and the random symmetric model with noise
correlated over ``corr_rows`` >= 2 rows (the lattice's second order in σ, the Born term of
eq. ``sevect``): :mod:`grainstress.models.tensorial.compare_peaks`.  The paper's continuum
constants (eqs. ``coeff1``, ``ctes2``, ``Gvw``) are not compared: on the lattice they overstate the
cone's shift 85-fold (docs/report/report.md, figure ``Gwdfig``), they do not apply.

With a no-tension rule (``model.no_tension``) the emission is nonlinear in the forces: only the
conserved profile is compared (the rules keep F_t parent by parent).
"""
from __future__ import annotations

import dataclasses

import numpy as np

from grainstress.comparison import Comparison, conservation_profile, moments_dof, reference_state


def comparisons(res) -> list[Comparison]:
    from grainstress.models.tensorial import compare_peaks

    ds, plan = res.dataset, res.plan
    out: list[Comparison] = conservation_profile(ds, plan) if plan.periodic else []
    if plan.no_tension:
        # the no-tension rules are nonlinear in the forces: no averaged lattice, no C2vect; only
        # the conservation of F_t (which they keep parent by parent) is exact
        return out
    mean = _mean_lattice(plan) if plan.corr_rows == 1 or not plan.noise_slots else None
    if mean is not None:
        out += _responses(ds, plan, mean)
        out += _walls_and_pile(ds, plan, mean)
    out += compare_peaks.comparisons(res, mean)
    out += _three_leg_correlation(ds, plan)
    return out


def _mean_coefficient(c):
    """The coefficient with its noise averaged: mean + scale·E[v] (E[v] = 0 but for the angle law)."""
    from grainstress.models.tensorial.scene import Random

    if c.kind != "random":
        return c
    v = Random(mean=0.0, sigma=c.sigma, distribution=c.law).v_mean()
    return dataclasses.replace(c, kind="constant", mean=c.mean + c.scale * v, scale=0.0, law="", sigma=0.0,
                               zmax=0.0, slot=-1)


def _mean_lattice(plan) -> dict:
    """Statistics of the averaged equation: the plan at its mean coefficients (float64, one realisation)."""
    from grainstress.models.tensorial.numpy import TKernel

    coefs = tuple(_mean_coefficient(c) for c in plan.coefs)
    extra = {}
    if plan.random_p:                 # d_t = 1 - p and η = (1 - p)tan²ψ are linear in p: use p̄ = p_M/2
        pbar = 0.5 * plan.p_value
        coefs = tuple(dataclasses.replace(c, mean=(1.0 - pbar) * plan.tan2) if c.name == "eta" else c
                      for c in coefs)
        extra = {"p_law": "fixed", "p_value": pbar, "spread_t": 1.0 - pbar}
    ov = plan.overload
    mean_plan = dataclasses.replace(
        plan, coefs=coefs, precision=type(plan.precision)("float64"), corr_rows=1, corr_columns=1,
        overload=type(ov)("uniform", ov.mean) if ov.random else ov, hist_depths=(), corr_depths=(),
        response_samples=0, fields=False, **extra)
    return reference_state(TKernel(mean_plan))


def centred(plan, n: int) -> np.ndarray:
    """x of each column relative to the source (wrapped into [-W/2, W/2) with periodic sides)."""
    x = np.arange(n) - plan.response_source
    return np.where(x >= n / 2, x - n, np.where(x < -n / 2, x + n, x)) if plan.periodic else x


def _responses(ds, plan, mean) -> list[Comparison]:
    if "response_mean" not in ds:
        return []
    out = []
    x = centred(plan, plan.width)
    order = np.argsort(x)
    for key, name, eq in (("response", "R", "R"), ("response_shear", "R_s", "R'")):
        if f"{key}_mean" not in ds:
            continue
        dof = moments_dof(ds, key)
        for j, dep in enumerate(ds.response_depth.values):
            th = mean[key].mean[j][order]
            keep = np.abs(th) > 1e-4 * np.abs(th).max()     # the body of the response (see the q-model)
            out.append(Comparison(
                f"response {name}(x, d={dep})", f"eq. {eq} on the lattice: the mean-coefficient response "
                "(Ito, white noise in depth)", x[order][keep],
                "x (columns from the source)", ds[f"{key}_mean"].sel(response_depth=dep).values[order][keep],
                ds[f"{key}_sem"].sel(response_depth=dep).values[order][keep], th[keep], exact=True, dof=dof))
    return out


def _walls_and_pile(ds, plan, mean) -> list[Comparison]:
    """Mean profile (open sides), outflow and pressure against the averaged equation (exact)."""
    out = []
    if "profile_mean" in ds and not plan.periodic:
        bound = ds.profile_sem.values * np.sqrt(plan.width)     # >= sem of the row mean (q-model's docstring)
        out.append(Comparison("profile <F_t>(d), open sides", "averaged equation (Ito): mean coefficients",
                              ds.depth.values, "depth", ds.profile_mean.values, bound, mean["profile"].mean,
                              exact=True, dof=moments_dof(ds, "profile") // plan.width,
                              err_source="bound sqrt(pooled variance / R) on the row mean's error"))
    if "outflow_mean" in ds:
        for s, side in enumerate(("left", "right")):
            out.append(Comparison(f"outflow of F_t, {side} side", "averaged equation (Ito): mean coefficients",
                                  ds.outflow_depth.values, "depth of the parents", ds.outflow_mean.values[:, s],
                                  ds.outflow_sem.values[:, s], mean["outflow"].mean[:, s], exact=True,
                                  dof=moments_dof(ds, "outflow")))
    if "pressure_mean" in ds:
        for j, dep in enumerate(ds.pressure_depth.values):
            out.append(Comparison(f"pressure F_t(x), d={dep}", "averaged equation (Ito): mean coefficients",
                                  ds.x.values, "column", ds.pressure_mean.sel(pressure_depth=dep).values,
                                  ds.pressure_sem.sel(pressure_depth=dep).values, mean["pressure"].mean[j],
                                  exact=True, dof=moments_dof(ds, "pressure")))
    return out


def _three_leg_correlation(ds, plan) -> list[Comparison]:
    from grainstress.theory.lattice_disorder import three_leg_correlation

    ov = plan.overload
    if "corr_mean" not in ds or plan.p_law != "uniform" or not plan.periodic or plan.grain_weight != 0.0 \
            or not ov.random or ov.mean != 0.0 or plan.pile_c:
        return []
    depths = [int(d) for d in ds.corr_depth.values]
    exact = three_leg_correlation(depths, plan.p_value, plan.tan_psi, plan.width, A0=ov.value)
    dof = moments_dof(ds, "corr")
    lag = ds.lag.values
    return [Comparison(f"correlation C(x, d={d})", "eq. C2vect on the lattice (exact; p uniform per grain)",
                       lag, "lag x (columns)", ds.corr_mean.sel(corr_depth=d).values,
                       ds.corr_sem.sel(corr_depth=d).values, exact[d][lag], exact=True, dof=dof)
            for d in depths]
