"""Section 3 figures, the disordered tensorial models simulated beside the paper's formulas:
``Gwdfig`` and ``Gsdfig`` (averaged response of the random symmetric model, eqs. ``RW``, ``Gvw``,
``Pvs``) and ``Cvectfig`` (tensorial correlation under a random overload, eq. ``Cohv``).

Paper's parameters: c0² = 0.6, ℓ_t = ℓ_x = a = 1 (footnote: σ_c ≈ 0.57); weak disorder
σ/σ_c = 0.32.  The theory panels are the paper's figures at those parameters.

Simulations (units: x in columns, depth t in rows, tan ψ = 1 so speeds are columns per row):

* random symmetric model, η = c0²(1 + v), c0² = 0.6, v uniform, constant over blocks of
  ``corr_rows`` = 4 rows and independent per column.  Noise redrawn every row (or every 2 rows)
  leaves the averaged response exactly bare (Itô; :mod:`grainstress.theory.lattice_disorder`), so the lattice needs
  blocks of rows.  The block noise stands for the paper's (σ, ℓ_t) by
  :func:`grainstress.theory.lattice_disorder.paper_disorder` (NOTES reading 21: ℓ_t = 3(L - 1)/4 = 2.25 rows); 4 rows
  is the shortest block at which the paper's σ_c maps to an admissible lattice noise
  (Lax–Friedrichs bound c0²(1 + √3 σ) ≤ tan²ψ, σ ≤ 0.385).  ``Gwdfig`` runs σ/σ_c = 0.32,
  ``Gsdfig`` σ/σ_c = 1 and the bound.  Error bars of quantities of the averaged response
  (centroid, width, exponents) are the spread of ``BATCHES`` independent batches.
* ``Cvectfig``: the three-leg model with p uniform on [0, 0.2] per grain under a random overload
  (the scene of tests/validation/test_tensorial_correlation_peak.py).

Each simulation is drawn with: the disorder-free lattice (it has its own diffusion γ0,
:func:`grainstress.theory.lattice_disorder.bare_gamma`), the lattice's own second-order (response) or exact
(correlation) theory, and the paper's formula at the mapped constants.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from grainstress import run
from grainstress.observables.layout import response_x
from grainstress.theory import B_tensorial_2d, R_x, renormalised, sigma_c
from grainstress.theory.tensorial import gamma_critical, lambda_critical, R_critical_x
from grainstress.theory import lattice_disorder as lt
from grainstress.report.figure import Figure, axes, save, scene

C0SQ = 0.6
C0 = float(np.sqrt(C0SQ))
CORR_ROWS = 4
BATCHES = 16


def _response_batches(base) -> dict:
    """Averaged response of a random symmetric scene (``Gwdfig``, ``Gsdfig-*``: c0² = 0.6, tan ψ = 1,
    uniform v), in batches: ``BATCHES`` runs of ``realisations // BATCHES`` realisations with seeds
    seed, seed + 1, ...

    Returns x (columns from the source, sorted, shape (width,)), and per response depth: ``mean`` and
    ``sem`` (over all realisations, per site, shape (width,)) and ``batch`` (each batch's average,
    shape (BATCHES, width)); ``wall`` seconds.
    """
    t0 = time.perf_counter()
    per = max(base.ensemble.realisations // BATCHES, 2)
    depths = list(base.observe.response.depths)
    batch = {d: [] for d in depths}
    var = {d: 0.0 for d in depths}
    for b in range(BATCHES):
        res = run(base.replace(**{"ensemble.realisations": per, "ensemble.seed": base.ensemble.seed + b}))
        ds = res.dataset
        for d in depths:
            x = response_x(res.plan, d)
            o = np.argsort(x)
            batch[d].append(ds.response_mean.sel(response_depth=d).values[o])
            var[d] = var[d] + ds.response_sem.sel(response_depth=d).values[o] ** 2
    out = {"x": x[o].astype(float), "wall": time.perf_counter() - t0, "realisations": per * BATCHES}
    for d in depths:
        out[d] = {"batch": np.array(batch[d]), "mean": np.mean(batch[d], axis=0),
                  "sem": np.sqrt(var[d]) / BATCHES}       # equal batches: sem of their mean
    return out


def _moments(x, batches, t):
    """(c, V) of the averaged response (:func:`grainstress.theory.lattice_disorder.half_moments`) and their batch errors."""
    per = np.array([lt.half_moments(x, b, t) for b in batches])
    c, V = lt.half_moments(x, batches.mean(axis=0), t)
    err = per.std(axis=0, ddof=1) / np.sqrt(len(per))
    return c, V, float(err[0]), float(err[1])


def _on_sites(x, t, density):
    """A continuum density sampled as site weights of the staggered sub-lattice (x + t even, spacing 2)."""
    return np.where((np.round(x).astype(int) + int(t)) % 2 == 0, 2.0 * density, 0.0)


def _gwd_panels(out: Path, *, x, on, avg, sem, realisations, R0, R2, Rpt, Rpaper, t, xi_th, Rth, xi_g, sc_g, xi_b,
                V_b, xi_s, sc_s, V_s) -> Path:
    """Gwdfig's three panels: the response, the rescaled right-hand peak, what the disorder changes."""
    fig, ax = axes(3)
    a = ax[0, 0]
    a.errorbar(x[on], avg[on], yerr=sem[on], fmt="o", ms=2, lw=0.6, label=f"simulation, {realisations} real.")
    a.plot(x[on], R0[on], "-", color="0.6", lw=1.6, label="lattice, no disorder")
    a.plot(x[on], Rpt[on], "k-", lw=0.8, label="lattice, 2nd order in σ")
    a.plot(x[on], Rpaper[on], "r--", lw=1, label="eq. Gvw (c_R, α, γ+γ0)")
    for s_ in (-1, 1):
        a.axvline(s_ * C0 * t, color="k", lw=0.4, ls=":")
    a.set_xlim(-1.3 * C0 * t, 1.3 * C0 * t)
    a.set_xlabel("x (columns)")
    a.set_ylabel(f"R(x, t={t}) per site")
    a.legend(fontsize=8)
    b = ax[0, 1]
    right = (xi_th > -4) & (xi_th < 4)
    b.plot(xi_th[right], Rth[right], "r-", lw=1, label="eq. Gvw, paper (ℓ_t = 1, t = 200)")
    keep = (xi_g > -4) & (xi_g < 4)
    b.plot(xi_g[keep], sc_g[keep], "r--", lw=1, label="eq. Gvw, mapped + γ0")
    kb = on & (x > 0) & (np.abs(xi_b) < 4)
    b.plot(xi_b[kb], R0[kb] * np.sqrt(2 * np.pi * V_b), "-", color="0.6", lw=1.6, label="lattice, no disorder")
    ks = on & (x > 0) & (np.abs(xi_s) < 4)
    b.errorbar(xi_s[ks], sc_s[ks], yerr=sem[ks] * np.sqrt(2 * np.pi * V_s), fmt="o", ms=2, lw=0.6,
               label="simulation")
    b.axhline(0, color="0.6", lw=0.5)
    b.set_xlabel(r"$\xi_-$ (each curve: its own $c_R t$ and width)")
    b.set_ylabel("rescaled right-hand peak")
    b.legend(fontsize=8)
    c = ax[0, 2]
    c.errorbar(x[on], (avg - R0)[on], yerr=sem[on], fmt="o", ms=2, lw=0.6, label="simulation - no disorder")
    c.plot(x[on], R2[on], "k-", lw=0.8, label="2nd order - no disorder")
    c.plot(x[on], (Rpaper - R0)[on] / 50, "r--", lw=1, label="(eq. Gvw - no disorder) / 50")
    c.axhline(0, color="0.6", lw=0.5)
    c.set_xlim(0, 1.3 * C0 * t)
    c.set_xlabel("x (columns)")
    c.set_ylabel("change of R due to disorder")
    c.legend(fontsize=8)
    return save(fig, out / "Gwdfig.png")


def _gwd_caption(*, s_lat, s_map, ell_map, t, realisations, g0, cR, alpha, gamma, neg, c_s, c_e, c_p, c_b, cRm,
                 V_s, V_e, V_p, V_b, V_g, gam, min_pull, sc_g, xi_g) -> str:
    """Gwdfig's caption: the measured peak speed and variance against second order and eqs. coeff1/ctes2."""
    ratio = (c_b - cRm) / (c_b - c_p)                      # against the second-order values
    wratio = (V_g - V_b) / (V_p - V_b)
    return (
        f"Averaged response for weak disorder σ/σ_c = 0.32, c0² = 0.6. Simulation: random symmetric model, "
        f"uniform v of rms σ = {s_lat:.4f} constant over blocks of {CORR_ROWS} rows and independent per column "
        f"(the paper's σ = {s_map:.4f}, ℓ_t = {ell_map:g}, ℓ_x = a: NOTES reading 21), tan ψ = 1, depth "
        f"t = {t}, {realisations} realisations in {BATCHES} batches (error bars of derived numbers: "
        f"their spread). Left: the simulation (points), the disorder-free lattice (grey, "
        f"under the black line), the lattice to second order in σ (black), and eq. Gvw at the paper's c_R, α, "
        f"γ for this disorder plus the lattice's own diffusion γ0 = (1 - c0²)/2 = {g0:.2f} (red dashed); dotted: "
        f"±c0 t. Centre: the right-hand peak rescaled, each curve in its own units (ξ− = (x - X_+)/(2V_+)^1/2); "
        f"solid red: the paper's figure (ℓ_t = ℓ_x = a, t = 200: c_R = {cR:.4f}, α = {alpha:.4f}, "
        f"γ = {gamma:.4f}, rescaled by 2(4π|γ̂|t)^1/2), asymmetric and negative beyond ξ− = {neg.min():.2f}. "
        f"Right: what the disorder changes, simulation against second order and against eq. Gvw (÷50). "
        f"Peak speed (half-centroid X_+/t): simulation {c_s:.5f} ± {c_e:.5f}, second order {c_p:.5f}, no "
        f"disorder {c_b:.5f} (= c0), eq. coeff1 {cRm:.5f}. Peak variance: simulation {V_s:.2f} ± {V_e:.2f}, "
        f"second order {V_p:.2f}, no disorder {V_b:.2f} (= (1 - c0²)t), eq. Gvw with γ + γ0 "
        f"({gam:.4f} + {g0:.2f}) {V_g:.2f}. The lattice does pull the peaks inside the cone, by what its own "
        f"second-order (Born) term predicts, but eqs. coeff1 and ctes2 overstate the shift {ratio:.0f}-fold and "
        f"the extra variance {wratio:.0f}-fold: a factor 2π of each is the normalisation of eq. sevect (NOTES "
        f"reading 35, figure coeff1), the rest is the lattice (their H(q,τ) ≈ τ needs c0Λℓ_t << 1; the lattice "
        f"has c0Λ = {C0 * np.pi:.1f} per row). No negative values (lowest site: {min_pull:.1f} standard errors); even the "
        f"paper's own curve, with the lattice's γ0 added, dips only to -{abs(sc_g[xi_g > 0].min()):.4f} "
        f"(centre, dashed).")


def Gwdfig(size: str, out: Path) -> Figure:
    """Eq. ``Gvw`` (weak disorder σ/σ_c = 0.32) beside the simulated averaged response.

    Theory data (the paper's figure, ℓ_t = 1, t = 200): ``x``, ``R_scaled`` = 2√(4π|γ̂|t)·R,
    ``xi_minus``, shape (2001,).  Simulation (depth H, t = H - 1 rows; arrays over the W columns
    x = ``sim_x``): ``sim_R``, ``sim_sem`` (site weights), ``bare_R`` (no disorder), ``pt_R``
    (second order, :func:`grainstress.theory.lattice_disorder.random_symmetric_response`), ``paper_R`` (eq. ``Gvw`` at
    the mapped c_R, α and γ + γ0, on the sites); scalars ``*_cR`` (half-centroid speed, columns per
    row) and ``*_V`` (half variance, column²) for sim (with ``_sem``), bare, pt, paper;
    ``sim_xi_minus``/``sim_R_scaled`` (sim right peak in its own units) and ``xi_dip_lo``,
    ``xi_dip_hi`` (where the paper's curve is negative).
    """
    # -- the paper's figure (footnote parameters)
    sig = 0.32 * sigma_c(C0SQ)
    cR, alpha, gamma = renormalised(C0SQ, sig)
    tt = 200.0
    ghat = gamma - 1j * cR * alpha
    scale = 2 * np.sqrt(4 * np.pi * abs(ghat) * tt)
    xth = np.linspace(-1.6 * cR * tt, 1.6 * cR * tt, 2001)
    Rth = R_x(xth, tt, cR, alpha, gamma) * scale
    xi_th = (xth - cR * tt) / np.sqrt(4 * abs(ghat) * tt)
    # -- the lattice at the same sigma/sigma_c
    sc = scene("Gwdfig", size, {"silo.width": 2 * 160 + 32, "silo.height": 161, "observe.response.depths": [161],
                                "observe.response.source": 160 + 16, "ensemble.realisations": 32000})
    H = sc.silo.height
    t = H - 1
    W = sc.silo.width                                     # 2t + 32: the cone and 16 columns beside it
    s_lat = lt.lattice_sigma(0.32, C0SQ, CORR_ROWS)
    assert (sc.model.sigma, sc.model.c0, sc.model.corr_rows) == (s_lat, C0, CORR_ROWS)
    s_map, ell_map = lt.paper_disorder(s_lat, CORR_ROWS)
    cRm, alm, gam = renormalised(C0SQ, s_map, ell_map)          # same c_R and α; γ scales with ℓ_t
    g0 = lt.bare_gamma(C0SQ)
    sim = _response_batches(sc)
    x = sim["x"]
    avg, sem = sim[H]["mean"], sim[H]["sem"]
    xp, R0, R2 = lt.random_symmetric_response(C0SQ, s_lat, CORR_ROWS, t, W)
    assert np.array_equal(xp, x)
    Rpt = R0 + R2
    Rpaper = _on_sites(x, t, R_x(x, t, cRm, alm, gam + g0))
    c_s, V_s, c_e, V_e = _moments(x, sim[H]["batch"], t)
    (c_b, V_b), (c_g, V_g) = (lt.half_moments(x, r, t) for r in (R0, Rpaper))
    c_p, V_p = lt.second_order_moments(x, R0, R2, t)
    # the right-hand peak in its own measured units: xi_- = (x - X_+)/sqrt(2 V_+), scale sqrt(2 pi V_+)
    on = (np.round(x).astype(int) + t) % 2 == 0
    xi_s = (x - c_s * t) / np.sqrt(2 * V_s)
    sc_s = avg * np.sqrt(2 * np.pi * V_s)
    xi_b = (x - c_b * t) / np.sqrt(2 * V_b)
    ghm = gam + g0 - 1j * cRm * alm
    xg = np.linspace(0, 1.6 * t, 1601)
    xi_g = (xg - cRm * t) / np.sqrt(4 * abs(ghm) * t)
    sc_g = R_x(xg, t, cRm, alm, gam + g0) * 2 * np.sqrt(4 * np.pi * abs(ghm) * t)
    neg = xi_th[(xi_th > 0) & (Rth < 0)]
    cone = on & (np.abs(x) <= t) & (sem > 0)
    min_pull = float((avg[cone] / sem[cone]).min())
    path = _gwd_panels(out, x=x, on=on, avg=avg, sem=sem, realisations=sim["realisations"], R0=R0, R2=R2, Rpt=Rpt,
                       Rpaper=Rpaper, t=t, xi_th=xi_th, Rth=Rth, xi_g=xi_g, sc_g=sc_g, xi_b=xi_b, V_b=V_b,
                       xi_s=xi_s, sc_s=sc_s, V_s=V_s)
    caption = _gwd_caption(s_lat=s_lat, s_map=s_map, ell_map=ell_map, t=t, realisations=sim["realisations"],
                           g0=g0, cR=cR, alpha=alpha, gamma=gamma, neg=neg, c_s=c_s, c_e=c_e, c_p=c_p, c_b=c_b,
                           cRm=cRm, V_s=V_s, V_e=V_e, V_p=V_p, V_b=V_b, V_g=V_g, gam=gam, min_pull=min_pull,
                           sc_g=sc_g, xi_g=xi_g)
    data = {"x": xth, "R_scaled": Rth, "xi_minus": xi_th,
            "sim_x": x, "sim_R": avg, "sim_sem": sem, "bare_R": R0, "pt_R": Rpt, "paper_R": Rpaper,
            "sim_cR": np.array(c_s), "sim_cR_sem": np.array(c_e), "sim_V": np.array(V_s), "sim_V_sem": np.array(V_e),
            "bare_cR": np.array(c_b), "bare_V": np.array(V_b), "pt_cR": np.array(c_p), "pt_V": np.array(V_p),
            "paper_cR": np.array(cRm), "paper_V": np.array(V_g), "c0": np.array(C0), "t": np.array(float(t)),
            "sim_xi_minus": xi_s, "sim_R_scaled": sc_s, "sim_R_scaled_sem": sem * np.sqrt(2 * np.pi * V_s),
            "xi_dip_lo": np.array(neg.min()), "xi_dip_hi": np.array(neg.max()),
            "min_pull": np.array(min_pull), "wall": np.array(sim["wall"])}
    return Figure("Gwdfig", path, caption, data)


def _gsd_paper_panel(a, lam, gam1, data: dict) -> None:
    """Gsdfig's left panel: eq. Pvs at t = 100, 400, 1600 (the paper's figure); its curves into ``data``."""
    for t in (100.0, 400.0, 1600.0):
        xi = np.linspace(-4, 4, 801)
        xx = xi * lam * t ** (2 / 3)
        R = R_critical_x(xx, t, lam, gam1) * lam * t ** (2 / 3)
        a.plot(xi, R, lw=1, label=f"t = {t:g}")
        data[f"xi_{t:g}"], data[f"R_{t:g}"] = xi, R
    a.set_xlabel(r"$\xi = x/(\lambda t^{2/3})$")
    a.set_ylabel(r"$\lambda t^{2/3} R$")
    a.set_title("eq. Pvs (paper, ℓ_t = 1)", fontsize=9)
    a.legend(fontsize=8)


def _gsd_scene(name: str, sig: float, scene_, ts: list, depths: list, W: int, lam: float, gamm: float, b,
               data: dict) -> float:
    """One Gsdfig scene: its half-centroid speeds and variances per depth against second order, their power
    laws in t (errors: the spread of the batches' own fits), and for ``crit`` its responses on panel ``b``;
    into ``data`` under ``name``.  Returns the simulation's wall time."""
    tt = np.array(ts, float)
    sim = _response_batches(scene_)
    x = sim["x"]
    cs, Vs, ce, Ve, cp, Vp = [], [], [], [], [], []
    per_b = []
    for t, d in zip(ts, depths):
        c_, V_, c_e, V_e = _moments(x, sim[d]["batch"], t)
        cs.append(c_), Vs.append(V_), ce.append(c_e), Ve.append(V_e)
        xp, R0, R2 = lt.random_symmetric_response(C0SQ, sig, CORR_ROWS, t, W)
        c2, V2 = lt.second_order_moments(xp, R0, R2, t)
        cp.append(c2), Vp.append(V2)
        per_b.append([lt.half_moments(x, bb, t) for bb in sim[d]["batch"]])
        if name == "crit":
            on = (np.round(x).astype(int) + t) % 2 == 0
            xi = x / (lam * t ** (2 / 3))
            sc = lam * t ** (2 / 3) / 2.0              # site weight -> density (sub-lattice spacing 2)
            line, = b.plot(xi[on], sim[d]["mean"][on] * sc, "o-", ms=1.5, lw=0.6, label=f"simulation t = {t}")
            xs = np.linspace(-12, 12, 961)
            b.plot(xs, R_critical_x(xs * lam * t ** (2 / 3), t, lam, gamm) * lam * t ** (2 / 3), "--",
                   color=line.get_color(), lw=0.8)
            data[f"sim_R_{t}"] = sim[d]["mean"]
            data["sim_x"] = x
    per_b = np.array(per_b)                       # (depth, batch, 2)
    lx = np.log(tt)
    xa = [np.polyfit(lx, np.log(per_b[:, k, 0] * tt), 1)[0] for k in range(per_b.shape[1])]
    wa = [np.polyfit(lx, 0.5 * np.log(per_b[:, k, 1]), 1)[0] for k in range(per_b.shape[1])]
    data[f"{name}_sigma"] = np.array(sig)
    data[f"{name}_c"], data[f"{name}_c_sem"] = np.array(cs), np.array(ce)
    data[f"{name}_V"], data[f"{name}_V_sem"] = np.array(Vs), np.array(Ve)
    data[f"{name}_pt_c"], data[f"{name}_pt_V"] = np.array(cp), np.array(Vp)
    data[f"{name}_pt_w_exp"] = np.array(np.polyfit(lx, 0.5 * np.log(np.array(Vp)), 1)[0])
    data[f"{name}_x_exp"] = np.array(np.polyfit(lx, np.log(np.array(cs) * tt), 1)[0])
    data[f"{name}_x_exp_sem"] = np.array(np.std(xa, ddof=1) / np.sqrt(len(xa)))
    data[f"{name}_w_exp"] = np.array(np.polyfit(lx, 0.5 * np.log(np.array(Vs)), 1)[0])
    data[f"{name}_w_exp_sem"] = np.array(np.std(wa, ddof=1) / np.sqrt(len(wa)))
    return sim["wall"]


def Gsdfig(size: str, out: Path) -> Figure:
    """Eq. ``Pvs`` (critical disorder, c_R = 0) beside the lattice at the mapped σ = σ_c and beyond.

    Theory data (the paper's figure, ℓ_t = 1): ``xi_{t}``, ``R_{t}`` for t = 100, 400, 1600 (801
    points, R scaled by λt^{2/3}).  Simulation at depths t = ``sim_t`` (shape (3,)): for each scene
    ``crit`` (σ/σ_c = 1 mapped) and ``bound`` (σ at the Lax–Friedrichs bound): ``{scene}_c`` and
    ``_c_sem`` (half-centroid speed, columns per row), ``{scene}_V``, ``_V_sem`` (half variance),
    ``{scene}_pt_c``, ``_pt_V``, ``_pt_w_exp`` (second-order lattice values), exponents
    ``{scene}_x_exp``/``_w_exp`` (and ``_sem``) of X_+ ∝ t^a and √V_+ ∝ t^b; ``pvs_c`` (eq.
    ``Pvs``'s half-centroid speed at the same t, mapped ℓ_t), ``pvs_x_exp``; ``sim_x``,
    ``sim_R_{t}`` (crit averaged response, site weights), ``c0``.
    """
    lam, gam1 = lambda_critical(C0SQ), gamma_critical(C0SQ)
    fig, ax = axes(3)
    data = {}
    _gsd_paper_panel(ax[0, 0], lam, gam1, data)
    big = {"silo.width": 2 * 400 + 32, "silo.height": 401, "observe.response.depths": [101, 201, 401],
           "observe.response.source": 400 + 16, "ensemble.realisations": 4000}
    scenes = {"crit": scene("Gsdfig-critical", size, big), "bound": scene("Gsdfig-bound", size, big)}
    depths = list(scenes["crit"].observe.response.depths)
    ts = [d - 1 for d in depths]
    W = scenes["crit"].silo.width                          # 2 t_max + 32
    s_crit = lt.lattice_sigma(1.0, C0SQ, CORR_ROWS)
    s_bound = 0.38                                 # just inside c0²(1 + √3 σ) <= 1, i.e. σ <= 0.3849
    _, ell_map = lt.paper_disorder(s_crit, CORR_ROWS)
    gamm = gamma_critical(C0SQ, ell_map)
    R = scenes["crit"].ensemble.realisations
    assert (scenes["crit"].model.sigma, scenes["bound"].model.sigma) == (s_crit, s_bound)
    b = ax[0, 1]
    wall = 0.0
    tt = np.array(ts, float)
    for name, sig in (("crit", s_crit), ("bound", s_bound)):
        wall += _gsd_scene(name, sig, scenes[name], ts, depths, W, lam, gamm, b, data)
    b.set_xlim(-12, 12)
    b.set_xlabel(r"$\xi = x/(\lambda t^{2/3})$")
    b.set_ylabel(r"$\lambda t^{2/3} R$")
    b.set_title(f"lattice at σ/σ_c = 1 (σ = {s_crit:.3f}, {CORR_ROWS}-row blocks); dashed: eq. Pvs", fontsize=9)
    b.legend(fontsize=8)
    # eq. Pvs measured with the same estimator, on the same sites
    x = data["sim_x"]
    pvs = []
    for t in ts:
        pvs.append(lt.half_moments(x, _on_sites(x, t, R_critical_x(x, t, lam, gamm)), t)[0])
    pvs = np.array(pvs)
    data["pvs_c"] = pvs
    data["pvs_x_exp"] = np.array(np.polyfit(np.log(tt), np.log(pvs * tt), 1)[0])
    c = ax[0, 2]
    for name, mk in (("crit", "o"), ("bound", "s")):
        sg = float(data[f"{name}_sigma"])
        c.errorbar(tt, data[f"{name}_c"] / C0, yerr=data[f"{name}_c_sem"] / C0, fmt=mk, ms=3,
                   label=f"X_+/(c0 t), σ = {sg:.3f}: X_+ ∝ t^{float(data[f'{name}_x_exp']):.3f}")
        wb = np.sqrt((1 - C0SQ) * tt)
        w_ = np.sqrt(data[f"{name}_V"])
        c.errorbar(tt, w_ / wb, yerr=data[f"{name}_V_sem"] / (2 * w_ * wb), fmt=mk, mfc="none", ms=3,
                   label=f"width/width(σ=0), σ = {sg:.3f}: width ∝ t^{float(data[f'{name}_w_exp']):.3f}")
    c.plot(tt, pvs / C0, "r--", lw=1, label=f"X_+/(c0 t) of eq. Pvs: X_+ ∝ t^{float(data['pvs_x_exp']):.3f}")
    c.axhline(1.0, color="k", lw=0.4, ls=":")
    c.set_xscale("log")
    c.set_xticks(tt, [f"{v:g}" for v in tt])
    c.minorticks_off()
    c.set_ylim(0, 1.25)
    c.set_xlabel("t (rows)")
    c.set_ylabel("relative to the disorder-free lattice")
    c.legend(fontsize=8, loc="center", frameon=False)          # the empty band between the points and X_+
    path = save(fig, out / "Gsdfig.png")
    data["sim_t"], data["c0"], data["wall"] = tt, np.array(C0), np.array(wall)
    cc, ce = data["crit_c"] / C0, data["crit_c_sem"] / C0
    cb = data["bound_c"] / C0
    caption = (
        "Response at critical disorder. Left: eq. Pvs (c_R = 0), the paper's figure: one broad double-humped "
        "peak of width ∝ t^{2/3}. The lattice cannot get there. At the mapped σ_c (uniform v of rms σ = "
        f"{s_crit:.4f} over blocks of {CORR_ROWS} rows, NOTES reading 21; the paper's ℓ_t = {ell_map:g}) the "
        f"averaged response keeps two peaks on the cone, c_R/c0 = {cc[-1]:.4f} ± {ce[-1]:.4f} at t = {ts[-1]} "
        f"(second-order lattice value {data['crit_pt_c'][-1] / C0:.4f}); at the Lax–Friedrichs bound "
        f"σ = {s_bound} (σ/σ_c = {s_bound / s_crit:.2f} mapped, 'strong disorder' for the paper) c_R/c0 = "
        f"{cb[-1]:.4f}. Centre: the simulation against ξ at t = {', '.join(map(str, ts))}: its peaks run out "
        "as t^{1/3}; eq. Pvs (dashed: same t, the mapped ℓ_t) stays at |ξ| < 2. Right: peak position "
        "X_+ ∝ t^a with "
        f"a = {float(data['crit_x_exp']):.4f} ± {float(data['crit_x_exp_sem']):.4f} (eq. Pvs: "
        f"{float(data['pvs_x_exp']):.3f}, → 2/3), width ∝ t^b with b = {float(data['crit_w_exp']):.3f} ± "
        f"{float(data['crit_w_exp_sem']):.3f} (diffusive 1/2, not 2/3). {R} realisations per scene "
        f"({BATCHES} batches). Among admissible noises (hyperbolicity needs η >= 0, i.e. "
        "v >= -1; Lax–Friedrichs c0²(1 + v) <= tan²ψ) the lattice has no σ_c: its renormalisation is "
        "second order in σ and saturates with the correlation depth instead of growing as Λ³ℓ_t "
        "(NOTES reading 23: the largest cone reduction found, c0² = 0.5 with the noise frozen in depth, is "
        "c_R/c0 ≈ 0.8).")
    return Figure("Gsdfig", path, caption, data)


def _second_peak(lag, C, ct):
    """Lag of the largest C beyond ct (half way to the expected 2ct), refined to a fraction of a column by
    the parabola through it and its two neighbours."""
    far = np.flatnonzero(lag > ct)
    i = int(far[np.argmax(C[far])])
    y0, y1, y2 = C[i - 1], C[i], C[i + 1]
    return float(lag[i] + 0.5 * (y0 - y2) / (y0 - 2 * y1 + y2))


def Cvectfig(size: str, out: Path) -> Figure:
    """Eq. ``Cohv`` beside the simulated correlation of the three-leg model under a random overload.

    Theory data (the paper's figure: random symmetric model, σ/σ_c = 0.32, t = 100): ``x``, ``B``
    (600 points), ``two_cR_t``.  Simulation (three-leg, tan ψ = 1, p uniform on [0, 0.2] per grain,
    random overload A0 = 1 per column, no grain weight): for each depth d in ``sim_depths``,
    ``sim_C_{d}``, ``sim_C_sem_{d}`` (C at lags ``sim_lag``, grain weight²), ``sim_B_{d}``,
    ``exact_C_{d}`` (:func:`grainstress.theory.lattice_disorder.three_leg_correlation`), ``cohv_B_{d}`` (eq. ``Cohv`` at
    c = √(1 - p̄) tan ψ and the lattice γ0 = p̄/4), ``sim_peak_{d}``, ``exact_peak_{d}`` (second peak of C,
    :func:`_second_peak`), ``two_ct_{d}``; ``c_lattice``, ``gamma_lattice``.
    """
    sig = 0.32 * sigma_c(C0SQ)
    cR, _, gamma = renormalised(C0SQ, sig)
    t_th = 100.0
    xth = np.linspace(0, 3 * cR * t_th, 600)
    Bth = B_tensorial_2d(xth, t_th, cR, gamma)
    # the lags reach 2.6 c t at the deepest depth, c = (1 - p_max/2)^1/2 tan ψ: int(2.6 · 0.9487 · 160) = 394
    s = scene("Cvectfig", size, {"silo.width": 1024, "silo.height": 161, "observe.depths": [41, 81, 161],
                                 "observe.correlation.max_lag": 394, "ensemble.realisations": 8000})
    p_max, tan_psi = s.model.p.p_max, s.model.tan_psi
    depths, W, R = list(s.observe.depths), s.silo.width, s.ensemble.realisations
    assert s.observe.correlation.max_lag == int(2.6 * np.sqrt(1 - p_max / 2) * (depths[-1] - 1))
    t0 = time.perf_counter()
    ds = run(s).dataset
    wall = time.perf_counter() - t0
    c_lat = float(np.sqrt(1 - p_max / 2) * tan_psi)
    g_lat = lt.bare_gamma(c_lat ** 2, tan_psi, 1 - p_max / 2, 1.0)
    exact = lt.three_leg_correlation(depths, p_max, tan_psi, W)
    first = lt.three_leg_correlation(depths, p_max, tan_psi, W, noise=False)
    lag = ds.lag.values.astype(float)
    data = {"x": xth, "B": Bth, "two_cR_t": np.array(2 * cR * t_th), "sim_lag": lag,
            "sim_depths": np.array(depths), "c_lattice": np.array(c_lat), "gamma_lattice": np.array(g_lat),
            "wall": np.array(wall)}
    fig, ax = axes(2)
    a = ax[0, 0]
    a.plot(xth, Bth, "k-", lw=1)
    a.axvline(2 * cR * t_th, color="0.6", lw=0.5, ls="--")
    a.set_xlabel("x")
    a.set_ylabel("B(x,t)")
    a.set_title(f"eq. Cohv, paper (c_R = {cR:.3f}, γ = {gamma:.3f}, t = {t_th:g})", fontsize=9)
    b = ax[0, 1]
    peaks = []
    for d in depths:
        t = d - 1
        C = ds.correlation.sel(corr_depth=d).values
        sem = ds.corr_sem.sel(corr_depth=d).values
        Cx = exact[d][: lag.size]
        Bs = C[0] - C
        Bc = B_tensorial_2d(lag, t, c_lat, g_lat)
        peak, peak_exact = _second_peak(lag, C, c_lat * t), _second_peak(lag, Cx, c_lat * t)
        peaks.append(peak)
        line = b.errorbar(lag, Bs, yerr=sem, fmt="o", ms=1.5, lw=0.5, label=f"simulation t = {t}")[0]
        b.plot(lag, Cx[0] - Cx, "-", color=line.get_color(), lw=0.8)
        b.plot(lag, Bc, "--", color=line.get_color(), lw=0.8)
        b.axvline(2 * c_lat * t, color=line.get_color(), lw=0.5, ls=":")
        data.update({f"sim_C_{d}": C, f"sim_C_sem_{d}": sem, f"sim_B_{d}": Bs, f"exact_C_{d}": Cx,
                     f"cohv_B_{d}": Bc, f"sim_peak_{d}": np.array(peak),
                     f"exact_peak_{d}": np.array(peak_exact), f"two_ct_{d}": np.array(2 * c_lat * t)})
    b.set_xlabel("x (columns)")
    b.set_ylabel("B(x,t) = C(0,t) - C(x,t)")
    b.set_title("three-leg, p ∈ [0, 0.2]: solid exact lattice, dashed eq. Cohv", fontsize=9)
    b.legend(fontsize=8)
    path = save(fig, out / "Cvectfig.png")
    d_last = depths[-1]
    caption = (
        "Tensorial correlation B(x,t) = C(0,t) - C(x,t) under a random overload. Left: eq. Cohv at the paper's "
        f"parameters (t = {t_th:g}): a dip of B (a peak of C) at x = 2c_R t (dashed). Right: the three-leg model "
        f"(tan ψ = 1, p uniform on [0, 0.2] per grain, overload of variance 1 per column, width {W}, {R} "
        f"realisations) at t = {', '.join(str(d - 1) for d in depths)} (points; error bars: sem "
        "of C(x)), with the exact lattice covariance (solid: eq. C2vect on the lattice, exact because p is "
        f"drawn per grain) and eq. Cohv (dashed) at c = (1 - p̄)^1/2 tan ψ = {c_lat:.4f} and the lattice's own "
        f"γ0 = p̄/4 = {g_lat:.3f}. The second peak of C sits at "
        + ", ".join(f"{p:.2f}" for p in peaks)
        + " (parabola through the top 3 lags), the exact lattice's at "
        + ", ".join(f"{float(data[f'exact_peak_{d}']):.2f}" for d in depths)
        + ", against 2ct = " + ", ".join(f"{2 * c_lat * (d - 1):.2f}" for d in depths)
        + " (c is not renormalised: p is independent of the forces it acts on)."
        + f" Eq. Cohv keeps only the first term of C2vect, at small k: its "
        f"plateau is lower by a structureless offset (C(0, t = {d_last - 1}): exact "
        f"{data[f'exact_C_{d_last}'][0]:.4f}, "
        f"of which the noise term {data[f'exact_C_{d_last}'][0] - first[d_last][0]:.4f}; eq. Cohv "
        f"{float(B_tensorial_2d(np.array(1e9), d_last - 1, c_lat, g_lat)):.4f}; simulation "
        f"{data[f'sim_C_{d_last}'][0]:.4f} ± {data[f'sim_C_sem_{d_last}'][0]:.4f}).")
    return Figure("Cvectfig", path, caption, data)
