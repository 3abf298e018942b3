"""The q-model's asymptotic laws against a results file: P(u) deep in the silo and the biased sandpile.

**P(u), u = w/<w>_d, against its mean-field law** (eq. ``recu``): the Gamma law of parameter N
for uniform q (eq. ``exptail``), the numerical fixed point of eq. ``recu``
(:func:`grainstress.theory.mean_field_fixed_point`) for bounded q (section 2.1).  Both are the
d -> ∞ limits; at depth d the histogram is narrower: its variance falls short of the limit v∞ by
Δ(d), with Δ(d)/v∞ ≈ r/√d (the uniform top row's negative neighbour correlations decay
diffusively).  Measured (NumPy reference, periodic, no overload, d = 16..512, 320-640
realisations; c_N of tests/validation/test_exptail_gamma_law.py for uniform q):

    N = 2: uniform r = 2.2 (c_2 = 1.1 over v∞ = 1/2); bounded q_max = 0.6, 0.75, 0.9: 1.5-1.95
    N = 3: uniform r = 1.5 (c_3 = 0.5 over v∞ = 1/3); bounded q_max = 0.6: 1.1

and, in every case, |P_d(u) - P∞(u)| - 4·sem <= 0.56·(Δ(d)/v∞)·max P∞ in every bin.  The
allowance is therefore ``R_N/√d · max P∞`` per bin, with R_N = 2.2 (N = 2), 1.5 (N = 3): the
largest measured relative shortfall, at least 1.8 times what the measured deviations need.  It
applies where it was measured: N = 2 or 3, d >= 16, periodic sides at least 4√d wide, no
overload, no bias, no pile.  Error bars: the spread between granules of 32 realisations
(:func:`grainstress.observables.histogram.hist_density_sem`), on bins holding at least 10 sites
per granule on average (so that a granule's fraction is near Gaussian).

**Edwards' biased sandpile** (eq. ``epe``, N = 2): the mean pressure profile against the
finite-volume solution of eq. ``epe`` (:func:`grainstress.theory.solve_epe`) at the lattice's
V0, D0 = (1 - V0²)/2 a²/row, ρ0 = 1/2 grain per a (a = half a column), edge speed c = pile_c/a,
t = d - 1 rows below the apex.  Allowance (5/t)·max w: the lattice and the continuum differ by
at most 4.5/t of the maximum (measured at fixed q, V0 = 0.1, 0.2, 0.4, 0.6 and t = 150, 199, 399:
3.0 % at t = 150, 0.4-0.8 % at t = 399; tests/models/q/test_pile_eps_epe.py has 0.5-0.6 % at
t = 400), so it is applied at t >= 150 only.  The exact comparison of the same profile is the averaged equation
(:mod:`grainstress.models.q.compare`).
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from grainstress.comparison import Comparison, moments_dof

SHORTFALL = {2: 2.2, 3: 1.5}
"""R_N: bound on √d·Δ(d)/v∞, the relative variance shortfall of P(u) at depth d (module docstring)."""
MIN_DEPTH_HIST = 16
MIN_SITES_PER_GRANULE = 10
EPE_ALLOW = 5.0
"""Allowance of the sandpile against eq. ``epe``: EPE_ALLOW/t of the profile's maximum."""
MIN_T_EPE = 150


def comparisons(res) -> list[Comparison]:
    out = _histograms(res)
    out += _epe(res.dataset, res.plan)
    return out


def _law(plan):
    """(label, cdf(u)) of the mean-field law of the plan's q family, or None."""
    from scipy import stats

    N, fam = plan.legs, plan.family
    if fam.name == "uniform":
        return (f"eq. exptail: Gamma law of parameter N={N}",
                lambda u: stats.gamma.cdf(u, a=N, scale=1.0 / N))
    if fam.name == "bounded":
        u, cdf = _bounded_cdf(N, fam.lam, max(8.0, 2.0 * plan.hist_umax))
        return (f"eq. recu: mean-field fixed point, bounded q (q_max={(1 + (N - 1) * fam.lam) / N:g}, N={N})",
                lambda x: np.interp(x, u, cdf))
    return None


@lru_cache(maxsize=16)
def _bounded_cdf(N: int, lam: float, u_max: float) -> tuple[np.ndarray, np.ndarray]:
    """(u, CDF) of the mean-field fixed point for bounded q (a few seconds: computed once per law)."""
    from scipy import stats

    from grainstress.theory.meanfield import mean_field_fixed_point

    # each q is (1 - λ)/N + λ·(a Beta(1, N-1) leg of the uniform simplex)
    qd = stats.beta(1, N - 1, loc=(1.0 - lam) / N, scale=lam)
    u, p, _ = mean_field_fixed_point(qd, N=N, u_max=u_max, n_u=1601)
    cdf = np.concatenate([[0.0], np.cumsum(0.5 * (p[1:] + p[:-1]) * np.diff(u))])
    return u, cdf / cdf[-1]


def _histograms(res) -> list[Comparison]:
    from grainstress.observables.histogram import HIST_FRAC, hist_density_sem

    ds, plan = res.dataset, res.plan
    if "hist_density" not in ds or plan.legs not in SHORTFALL or not plan.periodic or plan.bias_v0 \
            or plan.pile_c or plan.overload.kind != "none":
        return []
    sem = hist_density_sem(res)
    depths = [(j, int(d)) for j, d in enumerate(ds.hist_depth.values)
              if d >= MIN_DEPTH_HIST and plan.width >= 4.0 * np.sqrt(d)]
    law = _law(plan) if sem is not None and depths else None
    if law is None:
        return []
    label, cdf = law
    du = plan.hist_umax / plan.hist_bins
    edges = np.arange(plan.hist_bins + 1) * du
    p_inf = np.diff(cdf(edges)) / du                    # the law averaged over each bin
    granules = np.asarray(res.state[HIST_FRAC].n)
    out = []
    for j, d in depths:
        n = ds.hist_counts.sel(hist_depth=d).values
        G = int(granules[j].min())
        allow = SHORTFALL[plan.legs] / np.sqrt(d) * p_inf.max()
        out.append(Comparison(
            f"P(u) at d={d}", label, ds.w_bin.values, "u = w/<w>", ds.hist_density.sel(hist_depth=d).values,
            sem[j], p_inf, exact=False, mask=n >= MIN_SITES_PER_GRANULE * G, dof=G - 1, allow=allow,
            allow_source=f"finite depth, {SHORTFALL[plan.legs]}/sqrt(d) max P",
            err_source="spread between granules of 32 realisations"))
    return out


def _epe(ds, plan) -> list[Comparison]:
    from grainstress.formulae.lattice import row_shift
    from grainstress.theory import solve_epe

    a = (plan.legs - 1) / 2.0                      # columns per lattice unit a
    V0 = plan.bias_v0
    if "pressure_mean" not in ds or plan.legs != 2 or not plan.pile_c or plan.pile_cap \
            or not 0.0 < V0 < plan.pile_c / a or plan.overload.kind != "none" or not plan.periodic:
        return []
    c, D0 = plan.pile_c / a, (1.0 - V0 ** 2) / 2.0
    depths = [int(d) for d in ds.pressure_depth.values if d - 1 >= MIN_T_EPE]
    if not depths:
        return []
    sol = solve_epe(np.array([d - 1.0 for d in depths]), V0, D0, c=c, rho0=0.5, n_cells=1600)
    out = []
    for i, d in enumerate(depths):
        xa = (np.arange(plan.width) + row_shift(plan.legs, d - 1) - plan.pile_center) / a
        th = np.interp(np.abs(xa), sol.x[i], sol.w[i]) * plan.grain_weight / a   # weight per site
        th = np.where(np.abs(xa) <= c * (d - 1) + 1e-9, th, 0.0)
        sim = ds.pressure_mean.sel(pressure_depth=d).values
        out.append(Comparison(f"pile w(x) vs eq. epe, d={d}", f"eq. epe: V0={V0:g}, D0={D0:.3g} a^2/row",
                              xa * a, "x from the apex (columns)", sim, ds.pressure_sem.sel(pressure_depth=d).values,
                              th, exact=False, mask=(sim > 0) | (th > 0), dof=moments_dof(ds, "pressure"),
                              allow=EPE_ALLOW / (d - 1) * th.max(),
                              allow_source=f"lattice vs continuum, {EPE_ALLOW:g}/t of max (measured <= 4.5/t)"))
    return out
