"""Exact and continuum results of the tensorial model on 2+1-D lattices (figure ``corr3D``).

The lattice (``grainstress/models/tensorial3d``): layers stacked simply, a vertical leg and n
inclined legs per grain along the star e_k of :mod:`grainstress.formulae.layer_stars`, the
emission rule with coefficients (d_t, d_h, η) (three-leg: d_t = 1 - p, d_h = 1,
η = (1 - p)tan²ψ/2).  Everything follows from its amplification matrix M(κ) (:func:`amplification`)
and from one fact: a grain's p (or η) is independent of the forces it acts on.

* :func:`mean_response`: <(g_t, g_x, g_y)>(t) of a unit vertical force, by FFT of M(κ)^t (Itô:
  the mean coefficients' propagation, as eq. ``Q2`` in the scalar model).
* :func:`second_moment`: S(t) = Σ|r|²<g_t> = d_t·t + 2r²η·t(t - 1) column² exactly (r = τ/a;
  from the zeroth and first moments of the emission), so (1 - p)t² for the three-leg model:
  2(c0·t)² in lattice units, the 2+1-D wave response's ∫r² ∂_tG d²r = 2c0²t² (a ring at c0·t whose
  inside is negative: ∂_t of the paper's G0 ∝ (c0²t² - r²)^(-1/2), footnote ``3D``).
* :func:`covariance`: C_t(Δ) = <δσzz(i) δσzz(i+Δ)> under a random overload of variance A0² per
  site (and a uniform load of mean m_t), exactly, by the row recursion of the 3×3 covariance in
  Fourier space

      C_{t+1}(κ) = M̄(κ) C_t(κ) M̄(κ)† + var·(C_tt(Δ = 0, t) + m_t²)·u(κ) u(κ)†,

  u = ∂M/∂(noise)·e_t the emission pattern of a change of one grain's p (or v) per unit F_t:
  eq. ``C2vect`` on the lattice (first term from the mean coefficients, second the noise source
  ∝ C(0, t); ``noise=False`` drops it).  :func:`radial_average` bins it as the ``corr_radial``
  observable does (:func:`grainstress.observables.radial.lag_vectors`).
* the paper's figure ``corr3D`` is :func:`grainstress.theory.correlation.C_tensorial_3d`, the first
  term of eq. ``C2vect`` in two horizontal dimensions, (A0²/2π)∫_0^∞ k J0(kr) cos²(ckt) e^{-2γk²t} dk
  (A0² per unit area: a lattice site of area s carries A0²·s); its cos(2ckt) half is the cosine
  propagator of the 2+1-D wave equation at time 2t, whose front at r = 2ct (the two points at the
  bottom of a cone share its apex) smoothed by e^{-2γk²t} puts the peak at
  r ≈ 2ct + 0.78·√(2γt) over a negative trough at 2ct - 2.47·√(2γt) (:data:`FRONT_PEAK`,
  :data:`FRONT_TROUGH`: the extrema of ∫ q^½ cos(qz - π/4) e^{-q²} dq, J0's large-argument form).
  :func:`bare_gamma` is the lattice's own γ.

Units: in-layer spacings a across, rows τ down; speeds physical (c moves c/tan ψ spacings per row).
"""
from __future__ import annotations


import numpy as np

from grainstress.formulae.layer_stars import STARS
from grainstress.observables import radial

FRONT_PEAK = 0.779
"""(r - 2ct)/√(2γt) at the peak of the smoothed front (module docstring; to 3 digits)."""
FRONT_TROUGH = -2.470
"""(r - 2ct)/√(2γt) at the trough inside the front."""


def amplification(lattice: str, kappa: np.ndarray, spread_t: float, spread_h: float, eta: float,
                  tan_psi: float) -> np.ndarray:
    """M(κ) acting on (F_t, F_x, F_y) for κ of shape (..., 2) in axial index space: (..., 3, 3), complex.

    M_tt = 1 - d_t + (d_t/n)Σ_k e^{-iθ_k}, M_th = (2r/n)Σ_k e^{-iθ_k} e_kᵀ, M_ht = (2rη/n)Σ_k e^{-iθ_k} e_k,
    M_hh = (1 - d_h)I + (2d_h/n)Σ_k e^{-iθ_k} e_k e_kᵀ, θ_k = κ·(di_k, dj_k) (the child at j gets leg k
    of the parent at j - o_k), r = 1/tan ψ.
    """
    star = STARS[lattice]
    n, r = star.n, 1.0 / tan_psi
    off = np.asarray(star.offsets, dtype=np.float64)
    e = np.asarray(star.vectors, dtype=np.float64)
    ph = np.exp(-1j * (np.asarray(kappa, dtype=np.float64) @ off.T))      # (..., n)
    M = np.zeros(ph.shape[:-1] + (3, 3), complex)
    M[..., 0, 0] = 1.0 - spread_t + spread_t / n * ph.sum(-1)
    Se = ph @ e
    M[..., 0, 1:] = 2.0 * r / n * Se
    M[..., 1:, 0] = 2.0 * r * eta / n * Se
    M[..., 1:, 1:] = (1.0 - spread_h) * np.eye(2) + 2.0 * spread_h / n * np.einsum("...k,ki,kj->...ij", ph, e, e)
    return M


def three_leg(p: float, tan_psi: float) -> dict:
    """The coefficients (d_t, d_h, η) of the three-leg rule at middle-leg fraction p."""
    return {"spread_t": 1.0 - p, "spread_h": 1.0, "eta": 0.5 * (1.0 - p) * tan_psi * tan_psi}


def _kappa(width: int) -> np.ndarray:
    """(W, W, 2): κ = (κ_i, κ_j) of numpy's fft2 over a [j][i] layer."""
    k = 2.0 * np.pi * np.fft.fftfreq(width)
    kj, ki = np.meshgrid(k, k, indexing="ij")
    return np.stack([ki, kj], axis=-1)


def mean_response(lattice: str, width: int, depths, source: tuple[int, int], tan_psi: float, spread_t: float,
                  spread_h: float, eta: float) -> dict[int, np.ndarray]:
    """{depth: (3, W, W)} the mean (g_t, g_x, g_y) of a unit vertical force at grain ``source`` = (i, j)
    of row 0 on a periodic W × W layer, [component][j][i] (depth d is t = d - 1 rows below it)."""
    kap = _kappa(width)
    M = amplification(lattice, kap, spread_t, spread_h, eta, tan_psi)
    v = np.zeros((width, width, 3), complex)
    v[..., 0] = np.exp(-1j * (kap[..., 0] * source[0] + kap[..., 1] * source[1]))
    want = sorted(int(d) for d in depths)
    out = {}
    for t in range(want[-1]):
        if t + 1 in want:
            out[t + 1] = np.real(np.fft.ifft2(np.moveaxis(v, -1, 0), axes=(1, 2)))
        v = np.einsum("...ab,...b->...a", M, v)
    return out


def second_moment(t, spread_t: float, eta: float, tan_psi: float):
    """S(t) = Σ|r|²<g_t> = d_t·t + 2(η/tan²ψ)·t(t - 1) in column² (module docstring); (1 - p)t² for three-leg."""
    t = np.asarray(t, dtype=np.float64)
    return spread_t * t + 2.0 * eta / (tan_psi * tan_psi) * t * (t - 1.0)


def noise_pattern(lattice: str, kappa: np.ndarray, tan_psi: float, noise: str, c0sq: float = 0.0) -> np.ndarray:
    """u(κ) (..., 3): the emission of a unit change of one grain's p (three-leg: +F_t down the vertical leg,
    -F_t/n down each inclined one with its tan ψ·e_k horizontal part) or of its v (random symmetric:
    η = c0²(1 + v) moves 2r c0²F_t/n along each e_k), per unit F_t."""
    star = STARS[lattice]
    n = star.n
    off = np.asarray(star.offsets, dtype=np.float64)
    e = np.asarray(star.vectors, dtype=np.float64)
    ph = np.exp(-1j * (np.asarray(kappa, dtype=np.float64) @ off.T))
    u = np.zeros(ph.shape[:-1] + (3,), complex)
    if noise == "p":
        u[..., 0] = 1.0 - ph.sum(-1) / n
        u[..., 1:] = -tan_psi / n * (ph @ e)
    else:
        u[..., 1:] = 2.0 * c0sq / (tan_psi * n) * (ph @ e)
    return u


def covariance(lattice: str, width: int, depths, tan_psi: float, spread_t: float, spread_h: float, eta: float,
               noise: str = "p", variance: float = 0.0, c0sq: float = 0.0, A0: float = 1.0,
               with_noise: bool = True, means=None) -> dict[int, np.ndarray]:
    """{depth: (W, W)} the connected C_t(Δ) = <δσzz(i)δσzz(i+Δ)>, [Δj][Δi], under a random overload of
    variance A0² per site on a periodic W × W layer, exactly (module docstring).  (spread_t, spread_h, eta): the
    mean coefficients; ``noise`` "p" (three-leg, ``variance`` = var p) or "v" (random symmetric,
    ``variance`` = σ², η = c0²(1 + v)).  ``means``: <σzz> of rows 0, 1, ... (a uniform load: grain weight,
    the overload's mean), which the noise source sees through <σzz²> = C(0) + <σzz>²; None: zero."""
    kap = _kappa(width)
    M = amplification(lattice, kap, spread_t, spread_h, eta, tan_psi)
    Mh = np.conj(np.swapaxes(M, -1, -2))
    u = noise_pattern(lattice, kap, tan_psi, noise, c0sq)
    uu = u[..., :, None] * np.conj(u[..., None, :])
    C = np.zeros((width, width, 3, 3), complex)
    C[..., 0, 0] = A0 * A0
    want = {int(d) - 1: int(d) for d in depths}
    out = {}
    if 0 in want:
        out[want[0]] = np.real(np.fft.ifft2(C[..., 0, 0]))
    for t in range(1, max(want) + 1):
        local = float(np.real(C[..., 0, 0]).mean())          # C_tt(Δ = 0) of row t - 1
        if means is not None:
            local += float(means[t - 1]) ** 2
        C = M @ C @ Mh
        if with_noise:
            C = C + (variance * local) * uu
        if t in want:
            out[want[t]] = np.real(np.fft.ifft2(C[..., 0, 0]))
    return out


def radial_average(C: np.ndarray, lattice: str, max_lag: int) -> np.ndarray:
    """(max_lag + 1,) the mean of C(Δ) over the lag vectors of each unit annulus, as ``corr_radial`` averages
    a(Δ) (one of each pair ±Δ, :func:`grainstress.observables.radial.lag_vectors`)."""
    di, dj, k = radial.lag_vectors(lattice, max_lag)
    vals = C[dj % C.shape[0], di % C.shape[1]]
    return np.bincount(k, weights=vals, minlength=max_lag + 1) / np.bincount(k, minlength=max_lag + 1)


def bare_gamma(lattice: str, spread_t: float, spread_h: float, eta: float, tan_psi: float,
               theta: float | None = None) -> float:
    """γ of the disorder-free lattice (a²/row): its acoustic modes decay as e^{-γκ²t},
    γ = (d_t/4 + d_h·q(θ) - (τ/a)²η)/2 (:mod:`grainstress.models.tensorial3d.stability`), with q averaged
    over directions (3/8 on both stars) when ``theta`` is None.  Three-leg: (1 + 2p)/16 on average."""
    star = STARS[lattice]
    q = 0.375 if theta is None else star.quartic(theta)
    return 0.5 * (0.25 * spread_t + spread_h * q - eta / (tan_psi * tan_psi))


def peak_position(r: np.ndarray, C: np.ndarray, r_min: float) -> float:
    """r of the largest C beyond ``r_min``, refined by the parabola through it and its two neighbours."""
    far = np.flatnonzero(r > r_min)
    i = int(far[np.argmax(C[far])])
    if i == 0 or i == len(C) - 1:
        return float(r[i])
    y0, y1, y2 = C[i - 1], C[i], C[i + 1]
    step = r[i + 1] - r[i]
    return float(r[i] + 0.5 * step * (y0 - y2) / (y0 - 2 * y1 + y2))
