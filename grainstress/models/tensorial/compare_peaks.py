"""The tensorial response's peaks and the random symmetric model's second order, against a results file.

**Peaks** (eq. ``Pa``: the response's two peaks travel at ±c_R; with white noise c_R = c0).  The
simulation's estimators are per realisation: X_h, V_h (centroid and variance of the half h of
the response, mass m_h) give ``cone_speed`` = tan ψ·<X_+ - X_->/(2t) and ``peak_width`` =
√(<V_h> + var(X_h)).  The theory applies the same estimator to the averaged response (the
mean-coefficient lattice of :mod:`grainstress.models.tensorial.compare`, whose half centroid is
X̄_h = E[m_h X_h]/E[m_h]).  The two differ only through the fluctuations of m_h:

* E[X_h] - X̄_h = -Cov(X_h, m_h)/E[m_h], so |E[X_h] - X̄_h| <= sd(X_h)·sd(m_h)/E[m_h]
  (Cauchy-Schwarz; all three are stored): the allowance of c_R, times tan ψ/(2t) summed over
  the halves;
* V̄_h = E[m_h Y]/E[m_h] with Y = V_h + (X_h - X̄_h)², so width² differs from V̄_h by at most
  sd(m_h)/E[m_h]·(sd(V_h) + √3·var(X_h)) + (E[X_h] - X̄_h)², the fourth moment of X_h taken
  Gaussian: the allowance of the width (as √(V̄ + a) - √V̄).

**Random symmetric model, noise correlated over L = ``corr_rows`` >= 2 rows** (figure ``Gwdfig``):
the averaged response to second order in the noise on the lattice,
:func:`grainstress.theory.lattice_disorder.random_symmetric_response` (the Born term of
eq. ``sevect`` with the lattice propagator; exact for L = 2, where the second order vanishes and
no higher one exists: the noise turns F_t into F_x only, so two noisy rows in a row compose to
zero).  It applies to η = c0²(1 + v), η' = 1, μ = μ' = 0, d_t = d_x = 1, v uniform or clipped
gaussian independent per column, periodic sides.  Allowance: the O(σ⁴) remainder, taken as the
second-order term times (v_ext/v_max)², v_ext the noise's largest value and v_max = tan²ψ/c0² - 1
the stability bound's (the fraction of the admissible noise used, squared: at the bound the
series is O(1) off); measured against it in docs/report/report.md: c_R to 1e-5 (σ/σ_c = 0.32)
and 2e-4 (σ = σ_c mapped), where the allowance is 6 % and 54 % of the shift.
"""
from __future__ import annotations

import numpy as np

from grainstress.comparison import Comparison, moments_dof


def comparisons(res, mean) -> list[Comparison]:
    ds, plan = res.dataset, res.plan
    out: list[Comparison] = []
    if "cone_speed" in ds and mean is not None:
        out += _peaks(ds, plan, mean)
    if "response_mean" in ds and _second_order_noise(plan) is not None:
        out += _second_order(ds, plan)
    return out


def _sd(ds, key):
    return np.sqrt(np.maximum(np.nan_to_num(ds[f"{key}_var"].values), 0.0))


def _bias_x(ds):
    """Bound on |E[X_h] - X̄_h| per (depth, half): sd(X)·sd(m)/E[m]."""
    with np.errstate(invalid="ignore", divide="ignore"):
        return _sd(ds, "peak_x") * _sd(ds, "peak_mass") / np.abs(ds.peak_mass_mean.values)


def _width_allowance(ds, th):
    """Allowance of peak_width (depth, half) about the averaged response's widths ``th``."""
    with np.errstate(invalid="ignore", divide="ignore"):
        rel_m = _sd(ds, "peak_mass") / np.abs(ds.peak_mass_mean.values)
        a2 = rel_m * (_sd(ds, "peak_var") + np.sqrt(3.0) * np.nan_to_num(ds.peak_x_var.values)) + _bias_x(ds) ** 2
        return np.where(a2 > 0, a2 / (th + np.sqrt(th * th + a2)), np.where(a2 == 0, 0.0, np.nan))


def _peaks(ds, plan, mean) -> list[Comparison]:
    t = np.arange(plan.height, dtype=np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        k = np.where(t > 0, plan.tan_psi / (2.0 * t), np.nan)
    th = mean["peak_sep"].mean * k
    allow = k * _bias_x(ds).sum(axis=1)
    d = ds.depth.values
    label = "eq. Pa: half centroids of the averaged response (c_R = c0 = %.4g, white noise)" % plan.c0
    src = "Cauchy-Schwarz bound sd(X) sd(m)/E[m] of the mass weighting"
    out = [Comparison("cone speed c_R(t)", label, d, "depth", ds.cone_speed.values, ds.cone_speed_sem.values, th,
                      exact=True, dof=moments_dof(ds, "peak_sep"), allow=allow,
                      allow_source=src)]
    wth = np.sqrt(np.maximum(mean["peak_var"].mean, 0.0))
    wallow = _width_allowance(ds, wth)
    for h, side in enumerate(("left", "right")):
        out.append(Comparison(f"peak width, {side} peak", "widths of the averaged response's halves", d, "depth",
                              ds.peak_width.values[:, h], ds.peak_width_sem.values[:, h], wth[:, h], exact=True,
                              dof=moments_dof(ds, "peak_var"), allow=wallow[:, h],
                              allow_source=src + "; Gaussian 4th moment of X"))
    return out


def _second_order_noise(plan):
    """(c0², rms of v, v_ext/v_max, band modes or None) when the second-order lattice theory applies, else
    None (the band law: :func:`grainstress.theory.lattice_disorder.random_symmetric_response` with modes)."""
    from scipy import stats

    c = plan.coef
    eta = c["eta"]
    if (plan.corr_rows < 2 or plan.corr_columns != 1 or not plan.periodic or plan.spread_t != 1.0
            or plan.spread_x != 1.0 or plan.random_p or eta.kind != "random" or eta.law not in ("uniform", "gaussian", "band")
            or eta.scale != eta.mean or eta.mean <= 0.0 or c["eta_prime"].kind != "constant"
            or c["eta_prime"].mean != 1.0 or not c["mu"].is_zero or not c["mu_prime"].is_zero):
        return None
    if eta.law == "uniform":
        rms, v_ext = eta.sigma, np.sqrt(3.0) * eta.sigma
    elif eta.law == "band":                 # σ√(2/M) Σ_M cos: variance σ², |v| <= σ√(2M)
        rms, v_ext = eta.sigma, np.sqrt(2.0 * eta.modes) * eta.sigma
    else:                                   # σ·clip(z, ±z_max): E[clip²] in closed form
        z = eta.zmax
        var = (2 * stats.norm.cdf(z) - 1) - 2 * z * stats.norm.pdf(z) + 2 * z * z * stats.norm.sf(z)
        rms, v_ext = eta.sigma * np.sqrt(var), eta.sigma * z
    v_max = plan.tan2 / eta.mean - 1.0
    return (eta.mean, float(rms), float(v_ext / v_max) if v_max > 0 else np.inf,
            eta.modes if eta.law == "band" else None)


def _second_order(ds, plan) -> list[Comparison]:
    from grainstress.theory import lattice_disorder as ld

    c0sq, rms, frac, modes = _second_order_noise(plan)
    kappa = frac * frac
    W, L = plan.width, plan.corr_rows
    dof = moments_dof(ds, "response")
    out = []
    for dep in ds.response_depth.values:
        t = int(dep) - 1
        if t < 1:
            continue
        x, R0, R2 = ld.random_symmetric_response(c0sq, rms, L, t, W, plan.tan_psi, modes=modes)
        cols = (plan.response_source + x.astype(int)) % W
        th = R0 + R2
        keep = np.abs(th) > 1e-4 * np.abs(th).max()
        label = f"lattice second order in sigma (Born term, eq. sevect), L={L} rows"
        src = f"O(sigma^4): |R2| (v_ext/v_max)^2 = {kappa:.3g} |R2|"
        out.append(Comparison(f"response R(x, d={dep})", label, x[keep], "x (columns from the source)",
                              ds.response_mean.sel(response_depth=dep).values[cols][keep],
                              ds.response_sem.sel(response_depth=dep).values[cols][keep], th[keep], exact=False,
                              dof=dof, allow=kappa * np.abs(R2[keep]), allow_source=src))
        if "cone_speed" not in ds:
            continue
        c2, V2 = ld.second_order_moments(x, R0, R2, t)
        cb, Vb = ld.half_moments(x, R0, t)
        j = int(np.flatnonzero(ds.depth.values == dep)[0])
        bias = _bias_x(ds)[j]
        ca = kappa * abs(c2 - cb) * plan.tan_psi + plan.tan_psi / (2.0 * t) * bias.sum()
        out.append(Comparison(f"cone speed c_R, d={dep}", label, np.array([dep]), "depth",
                              ds.cone_speed.values[j:j + 1], ds.cone_speed_sem.values[j:j + 1],
                              np.array([c2 * plan.tan_psi]), exact=False, dof=moments_dof(ds, "peak_sep"),
                              allow=np.array([ca]), allow_source=src + " + mass weighting"))
        wth = np.sqrt(V2)
        wa = kappa * abs(V2 - Vb) / (2.0 * wth) + _width_allowance(ds, np.full(2, wth))[j][1]
        out.append(Comparison(f"peak width, right peak, d={dep}", label, np.array([dep]), "depth",
                              ds.peak_width.values[j:j + 1, 1], ds.peak_width_sem.values[j:j + 1, 1],
                              np.array([wth]), exact=False, dof=moments_dof(ds, "peak_var"), allow=np.array([wa]),
                              allow_source=src + " + mass weighting"))
    return out
