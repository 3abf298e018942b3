"""Lattice counterparts of the section 3 calculations, for the emission scheme the models use.

The paper's formulas (eqs. ``coeff1``, ``coeff2``, ``Gvw``, ``Pvs``, ``C2vect``, ``Cohv``) are
continuum results.  The simulated models are the conservative emission rule of
:mod:`grainstress.models.tensorial.formulae.emission` with d_t = d_x = 1 (random symmetric model: Lax–Friedrichs)
or the three-leg rule.  This module gives, for that lattice:

* :func:`bare_gamma` — the diffusion the disorder-free lattice already has (e^{-γ0 k² t});
* :func:`paper_disorder`, :func:`lattice_sigma` — which continuum (σ, ℓ_t) a lattice noise
  (rms σ_lat, constant over blocks of ``corr_rows`` rows, independent per column) stands for
  (reading 21 of ``grainstress/theory/NOTES.md``);
* :func:`coeff1_on_lattice`, :func:`born_cone_speed`, :func:`born_small_k` — eqs. ``coeff1``/``ctes2`` at a
  lattice noise (independent per column or band-limited), the lattice's own k → 0 cone speed at second
  order, and its cone shift and extra damping at one small k;
* :func:`random_symmetric_response` — the averaged response of the random symmetric model to
  second order in the noise: the same Born term as the paper's self-energy (eq. ``sevect``), with
  the lattice propagator in place of the continuum H(q, τ) ≈ τ;
* :func:`three_leg_correlation` — the exact covariance of σzz of the three-leg model with p drawn
  per grain, under a random overload: eq. ``C2vect`` on the lattice (exact, since p is white in
  depth: first term from the mean coefficients, second term the noise source ∝ C(0, t));
* :func:`half_moments` — the estimator of c_R and of the peak width used on every curve alike
  (:func:`second_order_moments` for the second-order response, corrected for its secular shift).

Units: x in columns (a = 1), depth t in rows (τ = 1), speeds physical (the lattice cone is
tan ψ = a/τ); arrays are indexed by column.  Used by the report's disorder figures
(:mod:`grainstress.report.disorder_figures`); tested in tests/theory/test_theory_lattice_disorder.py.
"""
from __future__ import annotations

import numpy as np

LAMBDA = np.pi          # the paper's cutoff π/a with a = 1 column (NOTES, reading 9)


def bare_gamma(c0sq: float, tan_psi: float = 1.0, spread_t: float = 1.0, spread_x: float = 1.0) -> float:
    """γ0 of the disorder-free lattice, in column²/row: its response is cos(c0 k t) e^{-γ0 k² t} + O(k³).

    From the small-k eigenvalues of the amplification matrix (``models/tensorial/stability.py``) with μ = μ' = 0:
    ln λ = ∓i r c0 k - [(d_t + d_x)/4 - r² c0²/2] k², r = 1/tan ψ.  Lax–Friedrichs (d = 1, tan ψ = 1):
    (1 - c0²)/2, i.e. each peak has variance (1 - c0²)·t exactly; three-leg (d_t = 1 - p,
    d_x = 1, c0² = (1 - p) tan²ψ): p/4.
    """
    r2 = 1.0 / (tan_psi * tan_psi)
    return 0.25 * (spread_t + spread_x) - 0.5 * r2 * c0sq


def paper_disorder(sigma_lat: float, corr_rows: int) -> tuple[float, float]:
    """(σ, ℓ_t) of the paper's ⟨v v⟩ = σ² g_x g_t that the lattice noise stands for.

    The paper's ``coeff1``/``coeff2`` need only I1 = ∫_0^∞ τ g_t = ℓ_t/4 and I2 = ∫_0^∞ τ² g_t = ℓ_t²/6
    (both hold for g_t a box of half-width ℓ_t and unit integral).  On the lattice the noise of
    rows m < n is the same with probability 1 - (n - m)/L (L = ``corr_rows``, block phase averaged)
    and the field it acts on has propagated n - m - 1 rows in between (the row of the first draw
    acts on forces that do not know it yet: Itô).  Matching Σ_s (1 - s/L)(s - 1)^j to I_j:
    σ² ℓ_t = (2/3)(L - 1)(L - 2) σ_lat² and ℓ_t = 3(L - 1)/4, so σ² = (8/9)(L - 2) σ_lat².
    L ≤ 2 gives σ = 0: no renormalisation, as the lattice (exactly, see
    :func:`random_symmetric_response`).  ℓ_x = a, g̃_x = 1 for noise independent per column.
    """
    L = int(corr_rows)
    if L <= 2:
        return 0.0, 0.75 * (L - 1)
    return float(np.sqrt(8.0 * (L - 2) / 9.0) * sigma_lat), 0.75 * (L - 1)


def lattice_sigma(sigma_over_sigma_c: float, c0sq: float, corr_rows: int) -> float:
    """σ_lat whose :func:`paper_disorder` is σ/σ_c = ``sigma_over_sigma_c``.

    σ_c² ℓ_t = 6/(c0² Λ³) (eq. ``coeff1`` at c_R = 0), so (σ/σ_c)² = (L - 1)(L - 2) c0² Λ³ σ_lat²/9.
    """
    L = int(corr_rows)
    if L <= 2:
        raise ValueError("corr_rows <= 2: the lattice noise is not renormalised at all (Itô)")
    return float(3.0 * sigma_over_sigma_c / np.sqrt((L - 1) * (L - 2) * c0sq * LAMBDA ** 3))


def noise_q2(width: int | None = None, modes: int | None = None) -> float:
    """Q = ∫ q² C̃_x(q) dq/2π / σ², the mean squared wavenumber of the noise across the row (1/column²).

    Noise independent per column (``modes`` None): π²/3, the paper's Λ³/(3π) at Λ = π.  Band-limited
    noise (law ``band``, M modes 2πn/W): the mean of (2πn/W)² over n = 1..M, which is the
    continuum's Λ³/(3π)·(π/Λ) only as M → ∞ (M = 4: 1.41 times more).  Eqs. ``coeff1``/``ctes2``
    need only σ²Λ³ = 3π σ_x² Q, with σ_x² the noise's x-integral (1 column for independent columns).
    """
    if modes is None:
        return float(np.pi ** 2 / 3.0)
    n = np.arange(1, int(modes) + 1)
    return float(np.mean((2.0 * np.pi * n / int(width)) ** 2))


def coeff1_on_lattice(c0sq: float, sigma_lat: float, corr_rows: int, tan_psi: float = 1.0,
                      width: int | None = None, modes: int | None = None) -> dict[str, float]:
    """Eqs. ``coeff1`` and ``ctes2`` for the lattice noise of a random symmetric scene, in lattice units.

    The scene's η = c0²(1 + v) moves c = c0/tan ψ columns per row; v has rms ``sigma_lat``,
    constant over blocks of L = ``corr_rows`` rows (ℓ_t = 3(L - 1)/4 rows and σ²ℓ_t = (2/3)(L - 1)(L - 2)σ_lat²
    per unit x-integral, :func:`paper_disorder`), independent per column or band-limited with ``modes``
    across ``width`` columns (:func:`noise_q2`).  With S = σ²ℓ_t·(π/2)·Q:

        c_R² = c² - c⁴ S   (eq. coeff1 at k = 0),   γ = c⁴ S ℓ_t / 3   (eq. ctes2, with its c0⁴),
        (σ/σ_c)² = c² S,   ε = c Λ ℓ_t   (Λ = π, or 2πM/W for the band).

    Eq. coeff1's H(q, τ) ≈ τ needs ε ≪ 1; the next order is relative O(ε²).  Returns ``c``, ``c_R``
    (NaN past σ_c), ``gamma`` (column²/row), ``sigma_over_sigma_c``, ``eps``, ``Lambda``, ``ell_t``.
    """
    L = int(corr_rows)
    c = float(np.sqrt(c0sq)) / tan_psi
    ell_t = 0.75 * (L - 1)
    s2l = (2.0 / 3.0) * (L - 1) * max(L - 2, 0) * sigma_lat * sigma_lat
    S = s2l * 0.5 * np.pi * noise_q2(width, modes)
    cr2 = c * c - c ** 4 * S
    lam = np.pi if modes is None else 2.0 * np.pi * int(modes) / int(width)
    return {"c": c, "c_R": float(np.sqrt(cr2)) if cr2 > 0 else float("nan"), "gamma": float(c ** 4 * S * ell_t / 3.0),
            "sigma_over_sigma_c": float(c * np.sqrt(S)), "eps": float(c * lam * ell_t), "Lambda": float(lam),
            "ell_t": ell_t}


def born_cone_speed(c0sq: float, sigma_lat: float, corr_rows: int, tan_psi: float = 1.0,
                    width: int | None = None, modes: int | None = None) -> float:
    """The k → 0 cone speed c_R (columns per row) of the lattice's second-order (Born) averaged response.

    The same Born term as :func:`random_symmetric_response`, summed as a self-energy per row: pairs of
    rows s + 1 apart share a block of L = ``corr_rows`` rows with weight (L - 1 - s)/L (block phase
    averaged), so at k → 0 the F_x ← F_t element of the row map, -i r η sin k, gains
    -(r c0² σ)² sin k Σ_s (L - 1 - s)/L · J_0(s), i.e.

        c_R²/c² = 1 - i r c0² σ_lat² Σ_{s=0}^{L-2} (L - 1 - s)/L · J_0(s),   c = c0/tan ψ,

    with J_0(s) = ⟨sin q [M0(q)^s]_tx⟩ over the noise's wavenumbers q (all of (-π, π] for noise
    independent per column, on a grid of ``width`` or 4096 points; ±2πn/W, n ≤ M, for the band).
    As c Λ ℓ_t → 0, J_0(s) → -i r s Q (:func:`noise_q2`) and c_R²/c² → 1 - c² σ_lat² Q (L - 1)(L - 2)/6:
    eq. ``coeff1`` at the mapped disorder (:func:`coeff1_on_lattice`) divided by 2π (NOTES reading 35).
    """
    r = 1.0 / tan_psi
    L = int(corr_rows)
    if modes is None:
        q = 2.0 * np.pi * np.fft.fftfreq(width or 4096)
    else:
        q = 2.0 * np.pi * np.arange(1, int(modes) + 1) / int(width)
    P = _powers(c0sq, r, q, max(L, 1))
    J0 = (np.sin(q)[None, :] * P[:, :, 0, 1]).mean(axis=1)
    s = np.arange(0, max(L - 1, 0))
    shift = (-1j * r * c0sq * sigma_lat ** 2 * ((L - 1 - s) / L * J0[s]).sum()).real
    return float(np.sqrt(c0sq) * r * np.sqrt(1.0 + shift))


def born_small_k(c0sq: float, sigma_lat: float, corr_rows: int, tan_psi: float, width: int, modes: int,
                 k_index: int = 1, rows: int | None = None) -> tuple[float, float]:
    """(δc/c, γ_extra): the cone shift and the extra damping of the lattice's second-order averaged response
    at the wavenumber k = 2π·``k_index``/``width``, band noise of ``modes`` modes, as t → ∞.

    The Born term of :func:`random_symmetric_response` at one k, R2(k, t) = -(r c0² σ)² sin k Σ_n
    [M0(k)^{t-1-n}]_tx Σ_{m in n's block} J_k(n-m-1) [M0(k)^m]_tt, grows secularly as
    t·Re(a λ₊^t) with λ₊ the forward eigenvalue of M0(k): a is the second-order change of ln λ₊ per row,
    fitted by least squares on the last two thirds of ``rows`` rows.  δc/c = -Im(a)/(c k) and
    γ_extra = -Re(a)/k² (column²/row), to be read against eq. ``ctes2``'s γ (:func:`coeff1_on_lattice`)
    for k ≪ Λ.  Default ``rows``: from six damping times 3/(γ0Λ²) of the bare lattice, doubled until both
    numbers change by less than 1e-3 relative (the band's intermediate wavenumbers k - q_n below Λ relax
    more slowly than Λ itself: at W = 2048, M = 64, ε = 0.46 the six damping times, 185 rows, give 3.6
    times the converged damping, 800 rows 1.001 times).
    """
    if rows is not None:
        return _born_small_k_fit(c0sq, sigma_lat, corr_rows, tan_psi, width, modes, k_index, int(rows))
    lam = 2.0 * np.pi * modes / width
    T = int(6.0 / (2.0 * bare_gamma(c0sq, tan_psi) * lam * lam))
    got = _born_small_k_fit(c0sq, sigma_lat, corr_rows, tan_psi, width, modes, k_index, T)
    for _ in range(8):
        T *= 2
        nxt = _born_small_k_fit(c0sq, sigma_lat, corr_rows, tan_psi, width, modes, k_index, T)
        done = all(abs(a - b) <= 1e-3 * abs(b) for a, b in zip(got, nxt))
        got = nxt
        if done:
            break
    return got


def _born_small_k_fit(c0sq, sigma_lat, corr_rows, tan_psi, width, modes, k_index, T: int) -> tuple[float, float]:
    """:func:`born_small_k` fitted over T rows."""
    r = 1.0 / tan_psi
    L = int(corr_rows)
    k = 2.0 * np.pi * k_index / width
    qs = 2.0 * np.pi * np.concatenate([k_index - np.arange(1, modes + 1), k_index + np.arange(1, modes + 1)]) / width
    Mk = _powers(c0sq, r, np.array([k]), 1)[1, 0]
    ev, V = np.linalg.eig(Mk)
    t = np.arange(T + 1)
    Pk = np.einsum("ij,tj,jk->tik", V, ev[None, :] ** t[:, None], np.linalg.inv(V))     # M0(k)^t, exact powers
    Pq = _powers(c0sq, r, qs, max(L, 1))
    J = (np.sin(qs)[None, :] * Pq[:, :, 0, 1]).sum(axis=1) / (2.0 * modes)          # J_k(s), s = 0..L
    Att, Atx = Pk[:, 0, 0], Pk[:, 0, 1]
    inner = np.zeros(T + 1, complex)
    for n in range(1, T):
        part = _same_block(J, Att, L, n)
        if part is not None:
            inner[n] = part
    from scipy.signal import fftconvolve
    R2 = np.zeros(T + 1)
    R2[1:] = (-(r * c0sq * sigma_lat) ** 2 * np.sin(k) * fftconvolve(Atx, inner)[:T]).real
    lp = ev[np.argmax(np.angle(ev))]
    tt = np.arange(T // 3, T + 1)
    e = lp ** tt
    (a1, a2, _, _), *_ = np.linalg.lstsq(np.stack([(tt * e).real, -(tt * e).imag, e.real, -e.imag], axis=1),
                                         R2[tt], rcond=None)
    (b1, b2), *_ = np.linalg.lstsq(np.stack([e.real, -e.imag], axis=1), Att[tt].real, rcond=None)
    a = (a1 + 1j * a2) / (b1 + 1j * b2)          # per unit amplitude of the bare wave
    c = np.sqrt(c0sq) * r
    return float(-a.imag / (c * k)), float(-a.real / (k * k))


def _same_block(J: np.ndarray, Att: np.ndarray, L: int, n: int):
    """The inner sum of the Born term at noise row n: Σ_{m < n in n's block of L rows} J[n-m-1]·[M0^m]_tt,
    summed over m (axis 0); None when row n opens its block (no earlier row shares its noise)."""
    m0 = (n // L) * L                           # first row of n's block
    if m0 >= n:
        return None
    ms = np.arange(m0, n)
    return (J[n - ms - 1] * Att[ms]).sum(axis=0)


def _powers(c0sq: float, r: float, k: np.ndarray, smax: int) -> np.ndarray:
    """M0(k)^s for s = 0..smax, shape (smax + 1, len(k), 2, 2): the Lax–Friedrichs row of η = c0², η' = 1.

    M0 = cos k·I - i r sin k·[[0, 1], [c0², 0]] acting on (F_t, F_x) (``models/tensorial/stability.py``, d = 1).
    """
    M = np.zeros((k.size, 2, 2), complex)
    M[:, 0, 0] = M[:, 1, 1] = np.cos(k)
    M[:, 0, 1] = -1j * r * np.sin(k)
    M[:, 1, 0] = -1j * r * c0sq * np.sin(k)
    out = np.empty((smax + 1, k.size, 2, 2), complex)
    out[0] = np.eye(2)
    for s in range(1, smax + 1):
        out[s] = out[s - 1] @ M
    return out


def random_symmetric_response(c0sq: float, sigma_lat: float, corr_rows: int, t: int, width: int,
                              tan_psi: float = 1.0, modes: int | None = None
                              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Averaged response of the random symmetric model on the lattice, to second order in the noise.

    Scene: η = c0²(1 + v), η' = 1, d_t = d_x = 1, v of rms ``sigma_lat`` (any law) constant over
    blocks of ``corr_rows`` rows starting at the source row and independent per column; periodic
    silo of ``width`` columns; unit vertical force at x = 0 of row 0, response at depth t rows
    below it (``response_depth`` = t + 1).  With V_m the noise part of row m (it moves
    ½ r c0² v(j±1) F_t(j±1) into F_x of child j),

        ⟨R⟩ = R0 + Σ_{m<n, same block} M0^{t-1-n} ⟨V_n M0^{n-m-1} V_m⟩ M0^m + O(σ⁴),

    i.e. in Fourier R2(k) = -(r c0² σ)² sin k Σ [M0(k)^{t-1-n}]_tx J(n-m-1) [M0(k)^m]_tt with
    J(s) = ∫ dq/2π sin q [M0(q)^s]_tx.  J(0) = 0: noise of adjacent rows does not act (Itô), so
    ``corr_rows`` <= 2 leaves the response bare.  This is the paper's Born term (eq. ``sevect``)
    with the lattice propagator; the paper's H(q, τ) ≈ τ would give J(s) ≈ -i s π²/3 instead.

    ``modes`` = M: the band-limited noise of law ``band`` (spectrum σ²/2M on the wavenumbers
    ±2πn/W, n = 1..M) in place of noise independent per column.  The intermediate wavenumber is then
    k - p for the noise's p, so J depends on k: J_k(s) = Σ_{±n} sin(k - q_n)[M0(k - q_n)^s]_tx / 2M.

    Returns x (columns, -width/2 .. width/2 - 1, sorted), R0 and R2 (shape (width,)), as site
    weights: Σ R0 = 1 and Σ R2 = 0.  Only the sites of the source's parity, x + t even, are
    reached (the staggered sub-lattice of d = 1).
    """
    r = 1.0 / tan_psi
    k = 2.0 * np.pi * np.fft.fftfreq(width)
    P = _powers(c0sq, r, k, t)
    SJ = np.sin(k)[None, :] * P[:, :, 0, 1]                          # sin q [M0(q)^s]_tx, (t + 1, W)
    if modes is None:                   # independent columns: every intermediate q alike, J(s)
        J = SJ.mean(axis=1)[:, None]
    else:                               # band: intermediate k ∓ q_n, J_k(s) of shape (t + 1, W)
        i = np.arange(width)
        J = sum(SJ[:, (i - n) % width] + SJ[:, (i + n) % width] for n in range(1, modes + 1)) / (2.0 * modes)
    Att, Atx = P[:, :, 0, 0], P[:, :, 0, 1]
    L = int(corr_rows)
    R2k = np.zeros(width, complex)
    for n in range(1, t):
        part = _same_block(J, Att, L, n)
        if part is not None:
            R2k += Atx[t - 1 - n] * part
    R2k *= -(r * c0sq * sigma_lat) ** 2 * np.sin(k)
    x = np.arange(width)
    x = np.where(x >= width // 2, x - width, x)
    o = np.argsort(x)
    return x[o].astype(float), np.real(np.fft.ifft(Att[t]))[o], np.real(np.fft.ifft(R2k))[o]


def three_leg_correlation(depths, p_max: float, tan_psi: float, width: int, A0: float = 1.0,
                          noise: bool = True) -> dict[int, np.ndarray]:
    """Exact C(x, t) = ⟨σzz(i) σzz(i+x)⟩ of the three-leg model, p uniform on [0, p_max] per grain.

    Random overload of variance A0² per top column, no grain weight, periodic silo of ``width``
    columns; ``depths`` are the scene's depths (t = depth - 1 rows below the loaded row).  With p
    independent of the forces it acts on, the 2×2 covariance closes row by row:

        C_{t+1}(k) = M̄(k) C_t(k) M̄(k)† + var(p)·C_tt(x=0, t)·u(k) u(k)†,

    M̄ the emission of the mean coefficients (d_t = 1 - p̄, η = (1 - p̄)tan²ψ) and
    u(k) = (1 - cos k, i r tan²ψ sin k) the emission pattern of a change of p (per unit F_t).  The
    first term is eq. ``C2vect``'s first term (cos²(c k t) e^{-2γ0 k² t} at small k, γ0 from
    :func:`bare_gamma`), the second its noise term (left out with ``noise=False``).  Returns
    {depth: C(x) for x = 0..width-1}.
    """
    k = 2.0 * np.pi * np.fft.fftfreq(width)
    pbar, varp = 0.5 * p_max, p_max * p_max / 12.0
    r, t2 = 1.0 / tan_psi, tan_psi * tan_psi
    cc, s = 1.0 - np.cos(k), np.sin(k)
    M = np.zeros((width, 2, 2), complex)
    M[:, 0, 0] = 1.0 - (1.0 - pbar) * cc
    M[:, 0, 1] = -1j * r * s
    M[:, 1, 0] = -1j * r * (1.0 - pbar) * t2 * s
    M[:, 1, 1] = 1.0 - cc
    Mh = M.conj().transpose(0, 2, 1)
    u = np.stack([cc, 1j * r * t2 * s], axis=1)
    uu = u[:, :, None] * u[:, None, :].conj()
    C = np.zeros((width, 2, 2), complex)
    C[:, 0, 0] = A0 * A0
    want = {int(d) - 1: int(d) for d in depths}
    out = {}
    for n in range(1, max(want) + 1):
        local = C[:, 0, 0].real.mean()          # C_tt(x = 0) at row n - 1
        C = M @ C @ Mh + (varp * local) * uu if noise else M @ C @ Mh
        if n in want:
            out[want[n]] = np.real(np.fft.ifft(C[:, 0, 0]))
    return out


def half_moments(x: np.ndarray, R: np.ndarray, t: float) -> tuple[float, float]:
    """(X_+/t, V_+) of the right half of a response: the centroid speed (columns per row) and the
    variance (column²) of the weights at x > 0, the site x = 0 counted ½, as the ``peak_x``
    observable does.  Applied alike to simulations and to theory curves sampled on the sites."""
    w = np.where(x > 0, R, np.where(x == 0, 0.5 * R, 0.0))
    m = w.sum()
    X = (x * w).sum() / m
    return float(X / t), float(((x - X) ** 2 * w).sum() / m)


def second_order_moments(x: np.ndarray, R0: np.ndarray, R2: np.ndarray, t: float) -> tuple[float, float]:
    """:func:`half_moments` of R0 + R2 (:func:`random_symmetric_response`), the variance corrected for the
    secular shift.  To order σ² the shift δ = X_+ - X_+(R0) enters as -δ·R0', whose variance about
    the new centroid is V0 - δ²; a real shift keeps V0, so δ² (order σ⁴, but growing as t²) is added
    back.  It matters once δ is a sizeable fraction of the width (Gsdfig: δ ≈ 2 columns at t = 400)."""
    c, V = half_moments(x, R0 + R2, t)
    c0, _ = half_moments(x, R0, t)
    return c, V + ((c - c0) * t) ** 2
