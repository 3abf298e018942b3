"""Sandpile with bias V0: eq. eps (D0 = 0) and the solver of eq. epe (figure pep)."""
import numpy as np
import pytest
from scipy import integrate

from grainstress.theory import (center_weight_large_t, epe_center_weight,
                                pile_profile_eps, solve_epe)

V0, C = 0.4, 1.0            # figure pep: V0/c = 0.4


def test_eps_profile_satisfies_epe_with_D0_zero_and_carries_pile_weight():
    # (i) total weight = rho0 c t^2 (quad of a piecewise-linear function with
    # the kinks as break points: rounding level, tol 1e-12);
    # (ii) d_t w + V0 d_x w = rho0 away from the kinks (central differences
    # of a linear function: exact up to rounding, tol 1e-8).
    t, rho0 = 2.0, 1.7
    f = lambda x: pile_profile_eps(x, t, V0, C, rho0)
    tot = integrate.quad(f, -C * t, C * t, points=[-V0 * t, 0, V0 * t])[0]
    assert tot == pytest.approx(rho0 * C * t**2, rel=1e-12)
    x = np.array([0.3, 0.5, 1.0, 1.5])
    h = 1e-5
    lhs = ((pile_profile_eps(x, t + h, V0, C, rho0) - pile_profile_eps(x, t - h, V0, C, rho0))
           + V0 * (pile_profile_eps(x + h, t, V0, C, rho0) - pile_profile_eps(x - h, t, V0, C, rho0))) / (2 * h)
    assert np.allclose(lhs, rho0, atol=1e-8)
    assert pile_profile_eps(0.0, t, V0, C) == 0.0        # minimum (dip) on the axis


@pytest.mark.parametrize("n", [500, 1000])
def test_epe_solver_with_D0_zero_reproduces_eps(n):
    # D0 = 0: the scheme is first-order upwind; the error sits at the kinks
    # and is observed as 1.24 h rho0 t (h = 1/n).  Tolerance 2 h rho0 t.
    sol = solve_epe([0.5, 1.0], V0, 0.0, C, n_cells=n)
    exact = pile_profile_eps(sol.x, sol.t[:, None], V0, C)
    err = np.abs(sol.w - exact).max(axis=1)
    assert np.all(err < 2.0 / n * sol.t)


def test_epe_solver_converges_to_eps_as_D0_to_0():
    # Physical smoothing of the kink at x = V0 t: max |w - eps| ~ sqrt(D0 t)
    # (observed 0.190, 0.069 for D0 = 1e-2, 1e-3: ratio 2.75 vs sqrt(10) =
    # 3.16; grid n = 2000 resolves sqrt(D0 t) >= 0.03).  Accept ratio 2.3..4.
    # The weight balance int w dx = rho0 c t^2 is exact with the no-flux
    # surface (BDF2 integrates the quadratic growth exactly): tol 1e-10.
    errs = []
    for D0 in (1e-2, 1e-3):
        sol = solve_epe([1.0], V0, D0, C, n_cells=2000)
        exact = pile_profile_eps(sol.x, sol.t[:, None], V0, C)
        errs.append(np.abs(sol.w - exact).max())
        total = 2 * sol.w[0].sum() * C * sol.t[0] / sol.s.size
        assert total == pytest.approx(C * sol.t[0] ** 2, rel=1e-10)
    assert 2.3 < errs[0] / errs[1] < 4.0


def test_epe_dirichlet_surface_also_tends_to_eps():
    # Alternative boundary reading w = 0 on the free surface: loses a little
    # weight through the surface (~3% at D0 = 1e-2, ~0.3% at 1e-3), and the
    # profile tends to eps like the no-flux one (same max error to 10%).
    lost = []
    for D0 in (1e-2, 1e-3):
        a = solve_epe([1.0], V0, D0, C, n_cells=1000, surface="dirichlet")
        b = solve_epe([1.0], V0, D0, C, n_cells=1000)
        ex = pile_profile_eps(a.x, a.t[:, None], V0, C)
        ea, eb = np.abs(a.w - ex).max(), np.abs(b.w - ex).max()
        assert ea == pytest.approx(eb, rel=0.1)
        lost.append(1 - 2 * a.w[0].sum() / a.s.size)
    assert 0 < lost[1] < lost[0] < 0.05


def test_pep_center_weight_scales_as_inverse_V0_squared_and_is_t_independent():
    # Figure pep insets: w(0,t) ~ 1/V0^2 at small V0, constant at large t.
    # Prediction derived in pile.center_weight_large_t: rho0 D0/V0^2.
    # D0 = 0.1, t >> D0/V0^2 (approach ~exp(-V0^2 t/4D0) < e^-10).  The
    # discretisation error is O(dx^2), dx = c t/n (observed 3e-4 at dx =
    # 0.015, 1.2e-3 at dx = 0.03).  Tolerance 3e-3 relative.
    D0 = 0.1
    w = {}
    for v, T in ((0.4, (30.0, 60.0)), (0.2, (60.0, 120.0))):
        sol = solve_epe(T, v, D0, C, n_cells=2000, t_start=T[0] / 100, rel_dt=5e-3)
        w[v] = epe_center_weight(sol)
        assert np.allclose(w[v], center_weight_large_t(v, D0), rtol=3e-3)
        assert w[v][1] == pytest.approx(w[v][0], rel=3e-3)      # t-independent
    assert w[0.2][0] / w[0.4][0] == pytest.approx(4.0, rel=3e-3)
