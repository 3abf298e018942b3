"""Figure ``coeff1`` (not a figure of the paper: issue 17, part 2): the renormalised cone of eq. ``coeff1``
measured where its approximation holds.

Eq. ``coeff1`` takes H(q, τ) ≈ τ in the self-energy (eq. ``sevect``), which needs c0Λℓ_t ≪ 1.  Noise
independent per column has Λ = π and the lattice c0Λ ≈ 2.4 per row (NOTES reading 22), so the scene
here (built-in ``coeff1``) uses the band-limited law instead: M random-phase modes across W = 128 columns
(Λ = 2πM/W), constant over blocks of 9 rows (ℓ_t = 6 rows), tan ψ = 2 (c = c0/2 = 0.387 columns per row),
antithetic pairs (v and -v) so that the first order of the noise cancels in the estimator.  Three mode
counts M = 2, 4, 8 give ε = cΛℓ_t = 0.23, 0.46, 0.91; two amplitudes each, the larger at |v| ≤ 0.95.

Measured: the half-centroid speed between depths 49 and 97 (t = 48, 96 rows), as the slope of the right
half's centroid, of the averaged response; its shift from the disorder-free lattice's slope at the same
depths, relative to c.  Error bars: the spread of 16 independent sub-ensembles (seeds 31, 32, ...).
Theory: the lattice's second-order (Born) response at the same depths and estimator
(:func:`grainstress.theory.lattice_disorder.random_symmetric_response`), its k → 0 cone speed
(:func:`~grainstress.theory.lattice_disorder.born_cone_speed`), and eq. ``coeff1`` at the mapped disorder
as printed and divided by 2π (:func:`~grainstress.theory.lattice_disorder.coeff1_on_lattice`; NOTES reading 35).
x axis: σ/σ_c as printed (σ_c from eq. ``coeff1`` at c_R = 0).  Upper right: the largest reachable σ/σ_c of a
noise that keeps η ≥ 0 (|v| < 1), against ε: σ_c lies where eq. ``coeff1`` does not hold.  Lower
left: the lattice's second-order extra damping at small k against eq. ``ctes2``/2π, over the block length.
Lower right: the extra width of the right peak (its variance less the bare lattice's, column²) at both
depths, simulated against the lattice second order.
Units: x in columns, t in rows, speeds in columns per row.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from grainstress.report.disorder_figures import _response_batches
from grainstress.report.figure import Figure, axes, save, scene
from grainstress.theory import lattice_disorder as lt

C0SQ = 0.6
MODES = (2, 4, 8)
SIGMA = {2: (0.24, 0.475), 4: (0.17, 0.335), 8: (0.12, 0.235)}     # the larger: |v| <= σ√(2M) <= 0.95


def point(base, modes: int, sigma: float) -> dict[str, float]:
    """One (M, σ) of the figure: the simulated shift and every theory's, relative to c (columns per row).

    ``base``: the ``coeff1`` scene at the realisations wanted.  Returns ``eps``, ``sigma_over_sigma_c``
    (as printed), ``sim`` and ``sim_sem`` (shift of the half-centroid slope from the bare lattice's,
    over c; error from the 16 sub-ensembles), ``born_t`` (the Born response's shift, same estimator),
    ``born0`` (k → 0 Born), ``coeff1`` and ``coeff1_2pi`` ((c - c_R)/c), ``wall`` (s); and at each response
    depth i = 1, 2 the extra width, the right half's variance (column²) less the bare lattice's:
    ``width_sim_i`` ± ``width_sim_sem_i`` (the 16 sub-ensembles) and ``width_born_i`` (the second order,
    :func:`~grainstress.theory.lattice_disorder.second_order_moments`).
    """
    m = base.model
    s = base.replace(**{"model.modes": modes, "model.sigma": sigma})
    d1, d2 = s.observe.response.depths
    W, L, tp = s.silo.width, m.corr_rows, m.tan_psi
    sim = _response_batches(s)
    x = sim["x"]

    def slope(R1, R2):
        X1 = lt.half_moments(x, R1, d1 - 1)[0] * (d1 - 1)
        X2 = lt.half_moments(x, R2, d2 - 1)[0] * (d2 - 1)
        return (X2 - X1) / (d2 - d1)

    per = np.array([slope(a, b) for a, b in zip(sim[d1]["batch"], sim[d2]["batch"])])
    born, widths = {}, {}
    for d in (d1, d2):
        xb, R0, R2 = lt.random_symmetric_response(C0SQ, sigma, L, d - 1, W, tp, modes=modes)
        assert np.array_equal(xb, x)
        born[d] = (R0, R0 + R2)
        _, dv, dv_born = extra_width(x, sim[d]["batch"], R0, R2, d - 1)
        widths[d] = (float(dv.mean()), float(dv.std(ddof=1) / np.sqrt(len(dv))), dv_born)
    bare = slope(born[d1][0], born[d2][0])
    th = lt.coeff1_on_lattice(C0SQ, sigma, L, tp, W, modes)
    c = th["c"]
    c2pi = np.sqrt(c * c - (c * c - th["c_R"] ** 2) / (2.0 * np.pi))
    return {"eps": th["eps"], "sigma_over_sigma_c": th["sigma_over_sigma_c"],
            "sim": float((bare - per.mean()) / c), "sim_sem": float(per.std(ddof=1) / np.sqrt(len(per)) / c),
            "born_t": float((bare - slope(born[d1][1], born[d2][1])) / c),
            "born0": float(1.0 - lt.born_cone_speed(C0SQ, sigma, L, tp, W, modes) / c),
            "coeff1": float(1.0 - th["c_R"] / c), "coeff1_2pi": float(1.0 - c2pi / c), "wall": sim["wall"],
            **{f"{k}_{i}": widths[d][j] for i, d in enumerate((d1, d2), 1)
               for j, k in enumerate(("width_sim", "width_sim_sem", "width_born"))}}


def extra_width(x: np.ndarray, batches, R0: np.ndarray, R2: np.ndarray, t: int) -> tuple[float, np.ndarray, float]:
    """(V0, ΔV per sub-ensemble, ΔV at second order) at t rows: V0 the right half's variance (column²) of the
    bare lattice's response R0 (:func:`~grainstress.theory.lattice_disorder.half_moments`), ΔV that of each
    sub-ensemble's averaged response in ``batches`` (n, width) less V0, and that of R0 + R2
    (:func:`~grainstress.theory.lattice_disorder.second_order_moments`) less V0; x, R0, R2 as returned by
    :func:`~grainstress.theory.lattice_disorder.random_symmetric_response`."""
    V0 = lt.half_moments(x, R0, t)[1]
    dv = np.array([lt.half_moments(x, r, t)[1] for r in batches]) - V0
    return V0, dv, float(lt.second_order_moments(x, R0, R2, t)[1] - V0)


def damping_ratio(L: int, eps: float = 0.114, modes: int = 32) -> float:
    """The lattice's second-order extra damping at k = Λ/``modes`` over eq. ``ctes2``/2π, for blocks of L rows
    at ε = cΛℓ_t (:func:`grainstress.theory.lattice_disorder.born_small_k`; c0² = 0.6, tan ψ = 2, σ = 0.3: the
    ratio does not depend on σ at second order)."""
    c = np.sqrt(C0SQ) / 2.0
    W = int(round(2 * np.pi * modes * c * 0.75 * (L - 1) / eps))
    _, gamma = lt.born_small_k(C0SQ, 0.3, L, 2.0, W, modes)
    return float(gamma / (lt.coeff1_on_lattice(C0SQ, 0.3, L, 2.0, W, modes)["gamma"] / (2 * np.pi)))


def reachable(eps: np.ndarray, modes: int = 1) -> np.ndarray:
    """The largest σ/σ_c (as printed) of band noise with ``modes`` modes and |v| ≤ 1 (σ = 1/√(2M)) at
    ε = cΛℓ_t, for blocks of many rows ((L - 1)(L - 2) → (4ℓ_t/3)²): (σ/σ_c)² = 2π c²σ²Q(4ℓ_t/3)²/6 with
    Q = Λ²(M + 1)(2M + 1)/(6M²) (:func:`grainstress.theory.lattice_disorder.noise_q2`)."""
    M = modes
    q_over_lam2 = (M + 1) * (2 * M + 1) / (6.0 * M * M)
    return np.sqrt(2.0 * np.pi * (1.0 / (2.0 * M)) * q_over_lam2 * (16.0 / 9.0) / 6.0) * np.asarray(eps)


def coeff1(size: str, out: Path) -> Figure:
    R = 65536 if size == "full" else 512
    base = scene("coeff1", size, None, **{"ensemble.realisations": R})
    fig, ax = axes(2, 2)
    a, b, dr, wd = ax[0, 0], ax[0, 1], ax[1, 0], ax[1, 1]
    data, rows = {}, []
    colours = dict(zip(MODES, ("C0", "C1", "C3")))
    for M in MODES:
        pts = [point(base, M, sg) for sg in SIGMA[M]]
        rows += pts
        xs = np.array([p["sigma_over_sigma_c"] for p in pts])
        col = colours[M]
        a.errorbar(xs, [p["sim"] for p in pts], yerr=[p["sim_sem"] for p in pts], fmt="o", color=col, ms=4,
                   capsize=2, label=f"simulation, M = {M} (ε = {pts[0]['eps']:.2f})")
        a.plot(xs, [p["born_t"] for p in pts], "x", color=col, ms=6)
        # the k -> 0 second order along σ at this M (σ/σ_c ∝ σ at fixed M)
        per_sigma = pts[-1]["sigma_over_sigma_c"] / SIGMA[M][-1]
        xx = np.linspace(0.0, xs.max() * 1.1, 50)
        c = np.sqrt(C0SQ) / base.model.tan_psi
        born0 = [1.0 - lt.born_cone_speed(C0SQ, x / per_sigma, base.model.corr_rows, base.model.tan_psi,
                                          base.silo.width, M) / c for x in xx]
        a.plot(xx, born0, "-", color=col, lw=0.8)
        for i, mk in ((1, "s"), (2, "o")):
            wd.errorbar([p[f"width_born_{i}"] for p in pts], [p[f"width_sim_{i}"] for p in pts],
                        yerr=[p[f"width_sim_sem_{i}"] for p in pts], fmt=mk, color=col, ms=4, capsize=2,
                        label=f"M = {M}, t = {base.observe.response.depths[i - 1] - 1}")
        for k in ("eps", "sigma_over_sigma_c", "sim", "sim_sem", "born_t", "born0", "coeff1", "coeff1_2pi",
                  "width_sim_1", "width_sim_sem_1", "width_born_1", "width_sim_2", "width_sim_sem_2", "width_born_2"):
            data[f"{k}_M{M}"] = np.array([p[k] for p in pts])
    xx = np.linspace(0.0, max(p["sigma_over_sigma_c"] for p in rows) * 1.1, 100)
    a.plot(xx, 1.0 - np.sqrt(1.0 - xx ** 2), "k--", lw=1, label="eq. coeff1 as printed")
    a.plot(xx, 1.0 - np.sqrt(1.0 - xx ** 2 / (2 * np.pi)), "k-", lw=1, label="eq. coeff1 / 2π")
    a.plot([], [], "kx", label="lattice second order, same depths")
    a.plot([], [], "k-", lw=0.8, alpha=0.5, label="lattice second order, k → 0 (colour: M)")
    a.set_xlabel("σ/σ_c (eq. coeff1 at the mapped disorder, as printed)")
    a.set_ylabel("cone shift (c - c_R)/c")
    a.legend(fontsize=7, frameon=False)
    eps = np.linspace(0.0, 3.0, 100)
    for M in (1, 2, 8):
        b.plot(eps, reachable(eps, M), label=f"|v| ≤ 1, M = {M}")
    b.plot(eps, reachable(eps, 1) / np.sqrt(2 * np.pi), "k:", label="M = 1, eq. coeff1 / 2π")
    b.axhline(1.0, color="grey", lw=0.8)
    b.axvspan(0.0, 0.3, color="green", alpha=0.1, label="next order ≤ 3 % (ε ≤ 0.3)")
    b.set_xlabel("ε = c Λ ℓ_t (eq. coeff1 needs ε ≪ 1)")
    b.set_ylabel("largest reachable σ/σ_c")
    b.legend(fontsize=7, frameon=False)
    blocks = (9, 17, 33, 65) if size == "full" else (9, 17, 33)
    ratios = [damping_ratio(L) for L in blocks]
    Ls = np.array(blocks, float)
    dr.plot(1.0 / (Ls - 1.0), ratios, "o", label="lattice second order, k = Λ/32 (ε = 0.114)")
    xl = np.linspace(0.0, 1.0 / (Ls.min() - 1.0) * 1.1, 50)
    dr.plot(xl, 1.0 + 4.0 * xl, "k-", lw=0.8, label="(L + 3)/(L - 1): the lattice moment Σ w s(s+2)")
    dr.axhline(1.0, color="k", ls="--", lw=0.8, label="eq. ctes2 / 2π")
    dr.axhline(2 * np.pi, color="grey", ls=":", lw=0.8, label="eq. ctes2 as printed (2π)")
    dr.set_xlabel("1/(L - 1), L = rows per noise block")
    dr.set_ylabel("extra damping γ / (eq. ctes2 / 2π)")
    dr.set_ylim(0.0, 7.0)
    dr.legend(fontsize=7, frameon=False)
    data["damping_L"], data["damping_ratio"] = Ls, np.array(ratios)
    top_w = max(max(p["width_born_2"], p["width_sim_2"]) for p in rows) * 1.15
    wd.plot([0.0, top_w], [0.0, top_w], "k-", lw=0.8, label="simulation = lattice second order")
    wd.set_xlabel("extra width at second order on the lattice, ΔV (column²)")
    wd.set_ylabel("simulated extra width ΔV (column²)")
    wd.legend(fontsize=7, frameon=False)
    path = save(fig, out / "coeff1.png")
    top = rows[-1]
    data["reach_eps"], data["reach_M1"] = eps, reachable(eps, 1)
    return Figure("coeff1", path, (
        "The renormalised cone of eq. coeff1 where its approximation H(q, τ) ≈ τ can hold: random symmetric "
        f"model with band-limited noise (M modes across 128 columns, 9-row blocks, tan ψ = 2, {R} realisations "
        "per point in 16 sub-ensembles, antithetic pairs). Left: the shift of the half-centroid speed between "
        "t = 48 and 96 rows, simulated (points, error bars: spread of the sub-ensembles) and at second order on "
        "the lattice (crosses: same depths; lines: k → 0), against eq. coeff1 as printed (dashed) and divided by "
        f"2π (solid). At M = 8 (ε = {top['eps']:.2f}), σ/σ_c = {top['sigma_over_sigma_c']:.3f}: simulated "
        f"{top['sim']:.2e} ± {top['sim_sem']:.1e}, second order {top['born_t']:.2e} (k → 0: {top['born0']:.2e}), "
        f"eq. coeff1 {top['coeff1']:.2e}, /2π {top['coeff1_2pi']:.2e}. As ε → 0 the lattice's second order "
        "tends to eq. coeff1 / 2π, with a next order of 0.29 ε²: the self-energy of eq. sevect carries a 2π "
        "that its own noise normalisation does not give (NOTES reading 35). Upper right: the largest σ/σ_c a noise "
        "with η ≥ 0 everywhere reaches, against ε: σ/σ_c ≈ 1 needs ε ≈ 1 even with one mode at |v| → 1 "
        "(as printed; 2.5 times further with the 2π removed), so σ_c lies outside the regime of eq. coeff1. "
        "Lower left: the lattice second order's extra damping (the width D_R) at k = Λ/32 over eq. ctes2 / 2π "
        f"against the block length L: {', '.join(f'{r:.3f}' for r in ratios)} for L = "
        f"{', '.join(map(str, blocks))}, on (L + 3)/(L - 1) -> 1 (NOTES reading 35). Lower right: the extra width "
        "of the right peak, its variance less the bare lattice's, simulated against the lattice second order at "
        f"both depths (M = 8, σ = {SIGMA[8][-1]}: {top['width_sim_2']:.3f} ± "
        f"{top['width_sim_sem_2']:.3f} against {top['width_born_2']:.3f} column² at t = 96); at these depths the "
        "peaks (~9 columns) are not yet wide beside 1/Λ, so this is the lattice's extra width, not yet the "
        "k << Λ limit D_R of eq. ctes2 (lower left)."),
        data, figure=fig)
