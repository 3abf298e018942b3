"""Figure ``corr3D`` (section 3, "the correlation function"): the stress correlation of a 2+1-D
packing under a random overload, simulated beside the paper's curve.

Paper: C(r, t) depends only on the radial distance r and, "as in two dimensions", peaks around
r = 2c_R t; its curve is the first term of eq. ``C2vect`` with a two-dimensional horizontal wave
vector (:func:`grainstress.theory.correlation.C_tensorial_3d`), drawn at the parameters of
``Cvectfig`` (c0² = 0.6, σ/σ_c = 0.32, t = 100).

Simulation: the built-in scene ``corr3d`` (the 2+1-D three-leg model on triangular layers, p
uniform on [0, 0.2] per grain, random overload of variance 1 per grain, no grain weight), run as
``RUNS`` independent sub-ensembles (seeds seed, seed + 1, ...): C(r, t) is their mean and its error
bar, and the error bar of the peak position, the spread between them.  Drawn with the exact
lattice covariance (:func:`grainstress.theory.tensorial3d.covariance`, binned as the observable)
and the paper's curve at the lattice's c = √((1 - p̄)/2)·tan ψ and γ
(:func:`grainstress.theory.tensorial3d.bare_gamma`).  Units: in-layer spacings and rows.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from grainstress import run
from grainstress.formulae.layer_stars import STARS
from grainstress.observables import radial
from grainstress.report.figure import Figure, axes, save, scene
from grainstress.theory import C_tensorial_3d, renormalised, sigma_c
from grainstress.theory import tensorial3d as t3

RUNS = 8
C0SQ = 0.6          # the paper's Cvectfig parameters (footnote: sigma_c = 0.57)


def bin_radii(lattice: str, max_lag: int) -> np.ndarray:
    """(max_lag + 1,) the mean |Δ| of the lag vectors of each unit annulus (the r of ``corr_radial``)."""
    di, dj, k = radial.lag_vectors(lattice, max_lag)
    x, y = STARS[lattice].position(di.astype(float), dj.astype(float))
    return np.bincount(k, weights=np.hypot(x, y), minlength=max_lag + 1) / np.bincount(k, minlength=max_lag + 1)


def simulate(s, runs: int = RUNS) -> dict:
    """C(r, t) of ``runs`` independent sub-ensembles of scene ``s`` (its realisations split among them):
    {depth: (runs, max_lag + 1)}."""
    n = s.ensemble.realisations // runs
    out: dict[int, list] = {d: [] for d in s.observe.depths}
    for k in range(runs):
        ds = run(s, **{"ensemble.realisations": n, "ensemble.seed": s.ensemble.seed + k}).dataset
        for d in out:
            out[d].append(ds.correlation_radial.sel(corr_depth=d).values)
    return {d: np.array(v) for d, v in out.items()}


def corr3D(size: str, out: Path) -> Figure:
    """The paper's corr3D curve beside the simulated C(r, t) of the 2+1-D three-leg model.

    Data: ``r``, ``C`` (the paper's curve, t = 100), ``two_cR_t``; ``sim_r`` (bin radii), ``sim_depths``,
    and for each depth d: ``sim_C_{d}``, ``sim_C_sem_{d}``, ``exact_C_{d}``, ``paper_C_{d}`` (the curve at
    the lattice's c, γ, at the bin radii), ``sim_peak_{d}`` ± ``sim_peak_sem_{d}``, ``exact_peak_{d}``,
    ``paper_peak_{d}``, ``front_peak_{d}`` (2ct + 0.779√(2γt)), ``two_ct_{d}``; ``c_lattice``, ``gamma_lattice``.
    """
    sig = 0.32 * sigma_c(C0SQ)
    cR, _, gamma = renormalised(C0SQ, sig)
    t_th = 100.0
    rth = np.linspace(0.0, 3.0 * cR * t_th, 600)
    Cth = C_tensorial_3d(rth, t_th, cR, gamma)
    s = scene("corr3d", size, {"silo.width": 128, "silo.height": 37, "observe.depths": [13, 25, 37],
                               "observe.correlation.max_lag": 64, "ensemble.realisations": 8192})
    m = s.model
    lat, W, L, p_max, tan_psi = m.lattice, s.silo.width, s.observe.correlation.max_lag, m.p.p_max, m.tan_psi
    depths = list(s.observe.depths)
    co = t3.three_leg(0.5 * p_max, tan_psi)
    c, g = float(np.sqrt(co["eta"]) / tan_psi), t3.bare_gamma(lat, tan_psi=tan_psi, **co)
    area = STARS[lat].metric[1]                        # area of a site: 1 (square), √3/2 (triangular)
    t0 = time.perf_counter()
    sims = simulate(s)
    wall = time.perf_counter() - t0
    exact = t3.covariance(lat, W, depths, tan_psi, **co, noise="p", variance=p_max * p_max / 12.0)
    r = bin_radii(lat, L)
    data = {"r": rth, "C": Cth, "two_cR_t": np.array(2 * cR * t_th), "sim_r": r, "sim_depths": np.array(depths),
            "c_lattice": np.array(c), "gamma_lattice": np.array(g), "wall": np.array(wall)}
    fig, ax = axes(2)
    a = ax[0, 0]
    a.plot(rth, Cth, "k-", lw=1)
    a.axvline(2 * cR * t_th, color="0.6", lw=0.5, ls="--")
    a.set_ylim(1.6 * Cth[rth > cR * t_th].min(), 1.6 * Cth[rth > cR * t_th].max())
    a.set_xlabel("r")
    a.set_ylabel("C(r,t)")
    a.set_title(f"paper: eq. C2vect, first term, 2+1 D (c_R = {cR:.3f}, γ = {gamma:.3f}, t = {t_th:g})", fontsize=9)
    b = ax[0, 1]
    lo, hi = 0.0, 0.0
    for d in depths:
        t = d - 1
        runs = sims[d]
        C, sem = runs.mean(axis=0), runs.std(axis=0, ddof=1) / np.sqrt(len(runs))
        Cx = t3.radial_average(exact[d], lat, L)
        Cp = C_tensorial_3d(r, t, c, g, A0=np.sqrt(area))
        peaks = np.array([t3.peak_position(r, x, c * t) for x in runs])
        pk = t3.peak_position(r, C, c * t)
        line = b.errorbar(r, C, yerr=sem, fmt="o", ms=2, lw=0.6, label=f"simulation t = {t}")[0]
        b.plot(r, Cx, "-", color=line.get_color(), lw=0.9)
        b.plot(r, Cp, "--", color=line.get_color(), lw=0.9)
        b.axvline(2 * c * t, color=line.get_color(), lw=0.5, ls=":")
        far = r > 0.5 * c * t
        lo, hi = min(lo, Cx[far].min()), max(hi, Cx[far].max())
        data.update({f"sim_C_{d}": C, f"sim_C_sem_{d}": sem, f"exact_C_{d}": Cx, f"paper_C_{d}": Cp,
                     f"sim_peak_{d}": np.array(pk), f"sim_peak_sem_{d}": np.array(peaks.std(ddof=1) / np.sqrt(len(peaks))),
                     f"exact_peak_{d}": np.array(t3.peak_position(r, Cx, c * t)),
                     f"paper_peak_{d}": np.array(t3.peak_position(r, Cp, c * t)),
                     f"front_peak_{d}": np.array(2 * c * t + t3.FRONT_PEAK * np.sqrt(2 * g * t)),
                     f"two_ct_{d}": np.array(2 * c * t)})
    b.set_ylim(1.8 * lo, 1.8 * hi)
    b.set_xlabel("r (in-layer spacings)")
    b.set_ylabel("C(r,t)")
    b.set_title(f"three-leg 2+1 D, {lat}, p ∈ [0, {p_max:g}]: solid exact lattice, dashed paper (lattice c, γ)",
                fontsize=8)
    b.legend(fontsize=8)
    path = save(fig, out / "corr3D.png")
    return Figure("corr3D", path, _caption(data, depths, W, s.ensemble.realisations, c, g, p_max, lat), data, figure=fig)


def _caption(data: dict, depths, W: int, R: int, c: float, g: float, p_max: float, lat: str) -> str:
    def each(key, fmt="{:.2f}"):
        return ", ".join(fmt.format(float(data[f"{key}_{d}"])) for d in depths)

    sims = ", ".join(f"{float(data[f'sim_peak_{d}']):.2f} ± {float(data[f'sim_peak_sem_{d}']):.2f}" for d in depths)
    return (
        "Correlation C(r,t) of σzz under a random overload in 2+1 D. Left: the paper's corr3D curve (the first "
        f"term of eq. C2vect with a two-dimensional wave vector) at the Cvectfig parameters: a peak near "
        f"r = 2c_R t (dashed). Right: the three-leg model on {lat} layers ({W} × {W}, tan ψ = 1, p uniform on "
        f"[0, {p_max:g}] per grain, overload of variance 1 per grain, {R} realisations in {RUNS} independent "
        f"sub-ensembles; error bars: their spread) at t = {', '.join(str(d - 1) for d in depths)}, with the exact "
        "lattice covariance (solid; exact because p is drawn per grain) and the paper's curve at the lattice's "
        f"c = ((1 - p̄)/2)^1/2 tan ψ = {c:.4f} and γ = {g:.4f} (dashed). The peak of C sits at {sims} "
        f"(parabola through the top 3 bins), the exact lattice's at {each('exact_peak')}, the paper's curve's at "
        f"{each('paper_peak')}, against 2ct = {each('two_ct')}: as in 2D (Cvectfig) the two points at the bottom "
        "of a cone share its apex, but the 2+1-D wave equation's cosine propagator has no sharp front: its "
        "smoothed front puts the peak beyond 2ct, at 2ct + 0.78(2γt)^1/2 = " + each("front_peak")
        + ", over a negative trough inside (2D: a symmetric peak on 2ct, eq. Cohv). c is not renormalised: p is "
        "independent of the forces it acts on.")
