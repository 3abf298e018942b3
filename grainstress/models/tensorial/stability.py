"""Von Neumann stability of the tensorial lattice scheme (:mod:`grainstress.models.tensorial.formulae.emission`).

With constant coefficients a Fourier mode e^{ikj} (j the column) is
multiplied once per row by

    M(k) = diag(1 - d_t·C, 1 - d_x·C) - i·r·sin k·B,   C = 1 - cos k,
    B = [[μ', η'], [η, μ]],   r = τ/a = 1/tan ψ,

and the scheme is stable when both eigenvalues have |λ| ≤ 1 for every k.
The characteristic speeds dx/dt (x and depth t in the same length unit)
are the eigenvalues of B,

    b± = (μ + μ')/2 ± √(((μ - μ')/2)² + η·η').

Necessary everywhere: B hyperbolic (((μ-μ')/2)² + ηη' ≥ 0; otherwise one
mode grows like e^{r·k·|Im b|} per row: the equations are elliptic).  Two
closed forms, both necessary *and* sufficient:

* d_t = d_x = d (0 ≤ d ≤ 1): M = (1 - dC)·I - i r sin k·B, so
  |λ|² = 1 - C·[2d - d²C - r²b²(2 - C)]; linear in C on [0, 2], hence
  stable ⟺ **r·max|b±| ≤ √d**.  For d = 1 this is Lax–Friedrichs' CFL
  condition c·τ/a ≤ 1: the stress cone must fit in the lattice cone.
* μ = μ' = 0 (any d_t, d_x ∈ [0, 1]): λ² - Tλ + D = 0 with real
  T = 2 - (d_t + d_x)C, D = (1 - d_tC)(1 - d_xC) + r²ηη'·C(2 - C).  Jury's
  conditions (|D| ≤ 1, |T| ≤ 1 + D) reduce to D ≤ 1, i.e.
  **r²·η·η' ≤ (d_t + d_x)/2**.  The three-leg model (d_t = 1 - p = r²η,
  η' = 1, d_x = 1) gives 1 - p ≤ 1 - p/2: stable for every p ∈ [0, 1] and
  every ψ; at k = π its eigenvalues are 2p - 1 and -1 (the marginal
  checkerboard mode of the staggered sub-lattice).

Otherwise (μ or μ' ≠ 0 and d_t ≠ d_x) the small-k condition
r²b² ≤ e_b = (l_b·D·ρ_b)/(l_b·ρ_b) (l, ρ the left/right eigenvectors of B,
D = diag(d_t, d_x)) is checked exactly and max_k |λ(M(k))| ≤ 1 on a grid of k.

Random coefficients: the frozen-coefficient condition is only necessary
(design note); it is checked at the mean coefficients and at every corner of
the box of extreme values of the noise variables (convexity of r·max|b| in
μ, μ' and monotonicity in ηη' make the corners sufficient for the box in the
two closed-form cases).
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

# relative slack for parameters that sit exactly on the bound (r = 1/tan ψ rounds)
REL_TOL = 1e-12
_K = np.concatenate([np.geomspace(1e-4, 1e-1, 64), np.linspace(0.1, math.pi, 2048)])


@dataclass(frozen=True)
class Point:
    """One set of local coefficients at which the frozen-coefficient condition is checked."""

    eta: float
    eta_prime: float
    mu: float
    mu_prime: float
    spread_t: float
    spread_x: float

    def describe(self) -> str:
        s = (f"eta = {self.eta:.6g}, eta_prime = {self.eta_prime:.6g}, mu = {self.mu:.6g}, "
             f"mu_prime = {self.mu_prime:.6g}")
        return s


def speeds(p: Point) -> tuple[float, float, float]:
    """(discriminant ((μ-μ')/2)² + ηη', b+, b-); b± are NaN when the discriminant is negative."""
    disc = 0.25 * (p.mu - p.mu_prime) ** 2 + p.eta * p.eta_prime
    half = 0.5 * (p.mu + p.mu_prime)
    if disc < 0:
        return disc, math.nan, math.nan
    s = math.sqrt(disc)
    return disc, half + s, half - s


def spectral_radius(p: Point, r: float, k: np.ndarray = _K) -> float:
    """max over k of |λ(M(k))| (closed-form eigenvalues of the 2×2 amplification matrix)."""
    C = 1.0 - np.cos(k)
    s = np.sin(k)
    a = 1.0 - p.spread_t * C - 1j * r * p.mu_prime * s
    b = -1j * r * p.eta_prime * s
    c = -1j * r * p.eta * s
    d = 1.0 - p.spread_x * C - 1j * r * p.mu * s
    half_tr = 0.5 * (a + d)
    root = np.sqrt(half_tr * half_tr - (a * d - b * c))
    return float(np.max(np.maximum(np.abs(half_tr + root), np.abs(half_tr - root))))


def _small_k_excess(p: Point, r: float) -> float:
    """max_b (r²b² - e_b): positive means modes of small k grow."""
    B = np.array([[p.mu_prime, p.eta_prime], [p.eta, p.mu]], dtype=float)
    D = np.diag([p.spread_t, p.spread_x])
    vals, right = np.linalg.eig(B)
    if abs(vals[0] - vals[1]) < 1e-12 * max(1.0, abs(vals[0])):
        return r * r * float(np.max(np.abs(vals))) ** 2 - 0.5 * (p.spread_t + p.spread_x)
    left = np.linalg.inv(right)          # rows are left eigenvectors
    worst = -math.inf
    for j in range(2):
        e = float(np.real(left[j] @ D @ right[:, j]) / np.real(left[j] @ right[:, j]))
        worst = max(worst, r * r * float(np.real(vals[j])) ** 2 - e)
    return worst


def violation(p: Point, r: float) -> str | None:
    """None when the frozen-coefficient scheme at ``p`` is stable, else what is violated (with the bound)."""
    disc, bp, bm = speeds(p)
    tan_psi = 1.0 / r
    if disc < -REL_TOL * max(1.0, abs(p.eta * p.eta_prime)):
        return (f"needs real characteristic speeds, ((mu - mu_prime)/2)^2 + eta*eta_prime >= 0 "
                f"(otherwise the equations are elliptic and no row-marching scheme is stable), "
                f"got {disc:.6g} at {p.describe()}")
    if p.spread_t == p.spread_x:
        d = p.spread_t
        c = max(abs(bp), abs(bm)) if disc >= 0 else abs(0.5 * (p.mu + p.mu_prime))
        bound = math.sqrt(d) * tan_psi
        if c > bound * (1.0 + REL_TOL):
            return (f"needs (tau/a)*c <= sqrt(d) (von Neumann; Lax-Friedrichs c*tau/a <= 1 for d = 1), i.e. "
                    f"c = |mu + mu_prime|/2 + sqrt(((mu - mu_prime)/2)^2 + eta*eta_prime) <= "
                    f"sqrt({d:.6g})*tan_psi = {bound:.6g}, got c = {c:.12g} at {p.describe()}")
        return None
    if p.mu == 0.0 and p.mu_prime == 0.0:
        e = 0.5 * (p.spread_t + p.spread_x)
        lhs = r * r * p.eta * p.eta_prime
        if lhs > e * (1.0 + REL_TOL):
            bound = math.sqrt(e) * tan_psi
            return (f"needs (tau/a)^2*eta*eta_prime <= (spread_t + spread_x)/2 (von Neumann), i.e. "
                    f"c = sqrt(eta*eta_prime) <= tan_psi*sqrt({e:.6g}) = {bound:.6g}, "
                    f"got c = {math.sqrt(max(p.eta * p.eta_prime, 0.0)):.12g} at {p.describe()}")
        return None
    excess = _small_k_excess(p, r)
    rho = spectral_radius(p, r)
    if excess > REL_TOL or rho > 1.0 + 1e-12:
        return (f"needs max_k |lambda(M(k))| <= 1 (von Neumann; at small k: (tau/a)^2*b^2 <= e_b for both "
                f"characteristic speeds b), got max |lambda| = {rho:.9g} and max (r^2 b^2 - e_b) = "
                f"{excess:.3g} at {p.describe()}")
    return None


def box_points(axes: list[list[dict]], base: dict, spreads: tuple[float, float]) -> list[Point]:
    """Every combination of the extreme values of independent noise variables.

    ``axes``: one list per noise variable of the coefficient overrides it can
    produce (its extremes); ``base``: the coefficients that do not vary.
    """
    out = []
    for combo in itertools.product(*axes) if axes else [()]:
        vals = dict(base)
        for over in combo:
            vals.update(over)
        out.append(Point(vals["eta"], vals["eta_prime"], vals["mu"], vals["mu_prime"], *spreads))
    return out
