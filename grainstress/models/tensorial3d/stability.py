"""Von Neumann stability of the 2+1-D tensorial scheme (:mod:`grainstress.models.tensorial3d.formulae.emission`).

With constant coefficients a Fourier mode e^{iκ·(i, j)} of the layer (κ in axial index space) is
multiplied once per row by the 3×3 matrix acting on (F_t, F_x, F_y)

    M(κ) = [[1 - d_t + d_t·A,   -i(2r/n)·Sᵀ              ],
            [-i(2rη/n)·S,       (1 - d_h)·I + (2d_h/n)·Q ]],

A = (1/n)Σ_k cos θ_k, S = Σ_k sin θ_k·e_k, Q = Σ_k cos θ_k·e_k e_kᵀ, θ_k = κ·(di_k, dj_k), r = τ/a
(the star being symmetric, the sums of the odd parts vanish; :func:`grainstress.theory.tensorial3d.amplification`).  Scaling F_h by 1/√η and by i
(η > 0) makes it the real matrix [[α, -bSᵀ], [bS, Q̃]] with b = 2r√η/n: its spectrum depends on
ψ and η only through r√η = c0·τ/a.

Small κ: the vertical force and the horizontal force along κ̂ form the acoustic pair,
1 - (d_t/4)|κ|² and 1 - d_h·q(κ̂)|κ|² on the diagonal, ±r c0|κ| off it, with q(θ̂) =
(1/n)Σ_k (e_k·θ̂)⁴ (:class:`grainstress.formulae.layer_stars.Star`), so |λ|² = 1 - (d_t/4 +
d_h q - r²c0²)|κ|² + O(|κ|³): the modes of small κ decay in every direction iff

    (τ/a)²·η ≤ d_t/4 + d_h·q_min,     q_min = 1/4 (square, on the diagonals), 3/8 (triangular),

i.e. c0 = √η ≤ tan ψ·√(d_t/4 + d_h q_min).  This is also sufficient: max_κ |λ(M(κ))| ≤ 1 holds
everywhere in the Brillouin zone up to this bound, for every d_t, d_h ∈ [0, 1] on both stars
(:func:`spectral_radius` on a κ grid; tests/models/tensorial3d/test_stability_bound.py).  For
d_t = d_h = 1 the square star's bound c0 ≤ tan ψ/√2 is a CFL condition: the stress cone must fit in
the lattice cone, which reaches |x| + |y| ≤ t·a per row (a diamond whose inscribed circle has
radius a/√2 per row); the triangular star's c0 ≤ tan ψ·√(5/8) lies inside its hexagon's
inscribed circle (√3/2), a bound set by the lattice's dispersion.  Also necessary: η ≥ 0 (for
η < 0 the equations are elliptic and modes grow as e^{r√|η|·|κ|} per row).

Three-leg rule (d_h = 1, η = d_t·tan²ψ/2, d_t = 1 - p): r²η = d_t/2 ≤ d_t/4 + q_min holds for
every p ∈ [0, 1] on both stars and for every ψ, so the three-leg model is unconditionally
stable, like its 2D counterpart.  On the square star p = 0 sits on the bound: the modes along
the diagonals neither decay nor grow at small κ (the disorder-free ring is sharpest there), and
at κ = (π, π) the eigenvalues are 2p - 1, -1, -1 (the checkerboard of the two sub-lattices
x + y + t even/odd, marginal as in 2D); p outside [0, 1] puts 2p - 1 outside [-1, 1].

Random coefficients: the frozen-coefficient condition is necessary only (design note); it is
checked at the mean coefficients and at both extremes of the noise (the bound is monotone in η).
"""
from __future__ import annotations

import math

import numpy as np

from grainstress.formulae.layer_stars import STARS, Star
from grainstress.theory.tensorial3d import amplification

REL_TOL = 1e-12     # relative slack for parameters exactly on the bound (r = 1/tan ψ rounds)


def bound(star: Star, spread_t: float, spread_h: float) -> float:
    """e = d_t/4 + d_h·q_min: the largest stable (τ/a)²·η."""
    return 0.25 * spread_t + spread_h * star.min_quartic


def violation(lattice: str, eta: float, tan_psi: float, spread_t: float, spread_h: float) -> str | None:
    """None when the frozen-coefficient scheme is stable at η, else what it violates (with the bound)."""
    star = STARS[lattice]
    if eta < -REL_TOL * max(1.0, abs(eta)):
        return (f"needs eta >= 0 (sigma_xx = sigma_yy = eta*sigma_zz; for eta < 0 the equations are elliptic and "
                f"no row-marching scheme is stable), got eta = {eta:.6g}")
    e = bound(star, spread_t, spread_h)
    lhs = eta / (tan_psi * tan_psi)
    if lhs > e * (1.0 + REL_TOL):
        return (f"needs (tau/a)^2*eta <= spread_t/4 + spread_h*q_min (von Neumann, modes of small k along the "
                f"{'diagonals' if star.name == 'square' else 'layer'}; q_min = {star.min_quartic:g} on the "
                f"{star.name} lattice), i.e. c0 = sqrt(eta) <= tan_psi*sqrt({e:.6g}) = "
                f"{tan_psi * math.sqrt(e):.6g}, got c0 = {math.sqrt(max(eta, 0.0)):.12g}")
    return None


def spectral_radius(lattice: str, spread_t: float, spread_h: float, eta: float, tan_psi: float,
                    points: int = 121) -> float:
    """max over a κ grid of |λ(M(κ))|: the Brillouin zone [-π, π]² (axial space covers it for both stars)
    plus a logarithmic ray of small κ along the axes and diagonals, where the bound is decided."""
    g = np.linspace(-math.pi, math.pi, points)
    kx, ky = np.meshgrid(g, g, indexing="ij")
    small = np.geomspace(1e-3, 0.3, 24)
    rays = [np.stack([small * c, small * s], -1) for c, s in ((1, 0), (0, 1), (1, 1), (1, -1), (2, 1), (1, 2))]
    kappa = np.concatenate([np.stack([kx.ravel(), ky.ravel()], -1)] + rays)
    M = amplification(lattice, kappa, spread_t, spread_h, eta, tan_psi)
    return float(np.abs(np.linalg.eigvals(M)).max())
