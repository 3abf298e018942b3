"""The closed-form stability bounds agree with brute-force von Neumann analysis (grainstress.models.tensorial.stability).

For random constant coefficients, "stable" by the closed forms ((τ/a)c ≤ √d
for d_t = d_x; (τ/a)²ηη' ≤ (d_t+d_x)/2 for μ = μ' = 0) or by the general
check must equal "max over 4201 k in [1e-4, π] (log-spaced below 0.05) of the spectral radius of M(k),
evaluated with numpy.linalg.eigvals, is ≤ 1 + 1e-9".  Points whose margin is
below 1e-3 are skipped (the brute force resolves small k only to k ~ 1e-4).
"""
import numpy as np
import pytest

from grainstress.models.tensorial.stability import Point, speeds, violation

K = np.concatenate([np.geomspace(1e-4, 0.05, 200), np.linspace(0.05, np.pi, 4001)])


def brute_radius(p: Point, r: float) -> float:
    C, s = 1 - np.cos(K), np.sin(K)
    M = np.empty((K.size, 2, 2), complex)
    M[:, 0, 0] = 1 - p.spread_t * C - 1j * r * p.mu_prime * s
    M[:, 0, 1] = -1j * r * p.eta_prime * s
    M[:, 1, 0] = -1j * r * p.eta * s
    M[:, 1, 1] = 1 - p.spread_x * C - 1j * r * p.mu * s
    return float(np.abs(np.linalg.eigvals(M)).max())


def margin(p: Point, r: float) -> float:
    disc, bp, bm = speeds(p)
    if disc < 0:
        return 1.0
    if p.spread_t == p.spread_x:
        return abs(np.sqrt(p.spread_t) - r * max(abs(bp), abs(bm)))
    if p.mu == 0 and p.mu_prime == 0:
        return abs(0.5 * (p.spread_t + p.spread_x) - r * r * p.eta * p.eta_prime)
    return 1.0


@pytest.mark.parametrize("case", ["equal-spreads", "no-mu", "general"])
def test_closed_form_bound_matches_brute_force(case):
    rng = np.random.default_rng({"equal-spreads": 1, "no-mu": 2, "general": 3}[case])
    checked = 0
    for _ in range(150):
        dt, dx = rng.uniform(0.05, 1.0, 2)
        eta, etap = rng.uniform(0.0, 1.5, 2)
        mu, mup = rng.uniform(-0.5, 0.5, 2)
        if case == "equal-spreads":
            dx = dt
        if case == "no-mu":
            mu = mup = 0.0
        p, r = Point(eta, etap, mu, mup, dt, dx), rng.uniform(0.5, 1.5)
        if margin(p, r) < 1e-3:
            continue
        closed = violation(p, r) is None
        brute = brute_radius(p, r) <= 1 + 1e-9
        checked += 1
        assert closed == brute, (p, r, violation(p, r), brute_radius(p, r))
    assert checked > 100


def test_three_leg_is_stable_for_every_p_and_psi():
    for p in np.linspace(0, 1, 11):
        for tan_psi in (0.2, 1.0, 5.0):
            pt = Point((1 - p) * tan_psi ** 2, 1.0, 0.0, 0.0, 1 - p, 1.0)
            assert violation(pt, 1 / tan_psi) is None
            assert brute_radius(pt, 1 / tan_psi) <= 1 + 1e-12
