"""The characteristics network's exact results, compared with a results file (its registry ``compare``).

What applies (section ``numerics``; the paper gives no closed form of the disordered network):

* Δ = 0: "there is strictly no diffusion in the absence of disorder, i.e. the Green function is
  exactly given by the sum of two δ-peaks" (eq. ``G0vectreal``): R = ½[δ(x - c0t) + δ(x + c0t)]
  and R_s = ±c0/2 on the two rays, generation n at x = ±n/2 columns and depth t = n·a/(2c0)
  (the ``gen_depth`` of every point);
* Δ > 0: the network and its speeds are symmetric under x -> -x about the source (the arching
  rule is mirrored), so the averaged response is even, <R(x)> = <R(-x)>, the shear response odd,
  and a sandpile's mean pressure is even about its axis: the comparison is of the antisymmetric
  part (R(x) - R(-x), x > 0) with zero, its error √(sem(x)² + sem(-x)²) (independent errors
  assumed; the two columns are positively correlated, which makes it conservative).

The weight conservation of the periodic silo, <F_t>(d) = d·w_g + mean overload
(:func:`grainstress.comparison.conservation_profile`), holds but in a disordered sandpile, where the
number of grains of a generation fluctuates at the pile's surface (``CPlan.nominal_means``).  The paper's tail exponent β ≈ 1.6 (t_D = 10a, Δ = 0.1) is not a
closed form and is not confirmed by this scheme (β = 2.02 ± 0.01 at its protocol,
tests/models/characteristics/test_tail_exponent_td10.py): it is not compared.
"""
from __future__ import annotations

import numpy as np

from grainstress.comparison import Comparison, conservation_profile, moments_dof


def comparisons(res) -> list[Comparison]:
    ds, plan = res.dataset, res.plan
    out: list[Comparison] = conservation_profile(ds, plan) if not (plan.random and plan.pile_c) else []
    if "response_mean" in ds:
        out += _delta_peaks(ds, plan) if not plan.random else _mirror_response(ds, plan)
    if "gen_depth_mean" in ds and not plan.random:
        out.append(Comparison("generation depth t(n)", "no disorder: t = n a/(2 c0) (regular network)",
                              ds.depth.values, "depth (generation + 1)", ds.gen_depth_mean.values,
                              np.zeros(plan.height), (ds.depth.values - 1) * plan.tau0, exact=True))
    if "pressure_mean" in ds and plan.random:
        out += _mirror_pressure(ds, plan)
    return out


def _wrapped(x, width):
    return np.where(x >= width / 2, x - width, np.where(x < -width / 2, x + width, x))


def _x(plan, depth: int) -> np.ndarray:
    from grainstress.observables.layout import response_x

    return _wrapped(response_x(plan, depth), plan.width)


def _delta_peaks(ds, plan) -> list[Comparison]:
    out = []
    for dep in ds.response_depth.values:
        n = int(dep) - 1
        x = _x(plan, int(dep))
        ray = _wrapped(np.array([0.5 * n, -0.5 * n]), plan.width)
        R, Rs = np.zeros(plan.width), np.zeros(plan.width)
        for sign, r in zip((1.0, -1.0), ray):
            on = np.isclose(x, r, rtol=0, atol=1e-9)
            R[on] += 0.5 if n else 1.0 / len(ray)
            Rs[on] += 0.5 * plan.c0 * sign if n else 0.0
        order = np.argsort(x)
        for key, name, th in (("response", "R", R), ("response_shear", "R_s", Rs)):
            if f"{key}_mean" in ds:
                out.append(Comparison(f"response {name}(x, d={dep})", "no disorder: two delta peaks at "
                                      "x = ±c0 t (eq. G0vectreal)", x[order], "x (columns from the source)",
                                      ds[f"{key}_mean"].sel(response_depth=dep).values[order],
                                      np.zeros(plan.width), th[order], exact=True))
    return out


def _mirror(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(i, j): columns with x_i > 0 and x_j = -x_i."""
    where = {round(2.0 * v): k for k, v in enumerate(x)}
    pairs = [(i, where[round(-2.0 * v)]) for i, v in enumerate(x) if v > 0 and round(-2.0 * v) in where]
    return (np.array([p[0] for p in pairs], int), np.array([p[1] for p in pairs], int)) if pairs else \
        (np.zeros(0, int), np.zeros(0, int))


def _antisymmetric(name, label, x, mean, sem, sign, dof) -> Comparison:
    i, j = _mirror(x)
    return Comparison(name, label, x[i], "x > 0", mean[i] - sign * mean[j], np.hypot(sem[i], sem[j]),
                      np.zeros(i.size), exact=True, dof=dof)


def _mirror_response(ds, plan) -> list[Comparison]:
    out = []
    for dep in ds.response_depth.values:
        x = _x(plan, int(dep))
        for key, name, sign in (("response", "R(x) - R(-x)", 1.0), ("response_shear", "R_s(x) + R_s(-x)", -1.0)):
            if f"{key}_mean" in ds:
                out.append(_antisymmetric(
                    f"{name}, d={dep}", "mirror symmetry of the disordered network (exact)", x,
                    ds[f"{key}_mean"].sel(response_depth=dep).values, ds[f"{key}_sem"].sel(response_depth=dep).values,
                    sign, moments_dof(ds, key)))
    return out


def _mirror_pressure(ds, plan) -> list[Comparison]:
    from grainstress.formulae.lattice import row_shift

    out = []
    for dep in ds.pressure_depth.values:
        x = _wrapped(np.arange(plan.width) + row_shift(2, int(dep) - 1) - plan.pile_center, plan.width)
        out.append(_antisymmetric(f"pressure w(x) - w(-x), d={dep}", "mirror symmetry about the pile's axis (exact)",
                                  x, ds.pressure_mean.sel(pressure_depth=dep).values,
                                  ds.pressure_sem.sel(pressure_depth=dep).values, 1.0, moments_dof(ds, "pressure")))
    return out
