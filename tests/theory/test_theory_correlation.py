"""Correlation functions: eqs. CFC, CSC (scalar), Cohv and figure corr3D.

Independent evaluations: a direct numerical solution of eq. C1 (exponential
integrator, in grainstress.theory.solve_C1, which never uses the closed
forms), numerical inverse Fourier transforms, and an inverse Abel transform.
"""
import numpy as np
import pytest
from scipy import integrate

from grainstress.theory import (B_constant_overload, B_random_overload,
                                B_tensorial_2d, B_tensorial_3d,
                                C_tensorial_3d, a0_random_overload,
                                b0_constant_overload, renormalised, sigma_c,
                                solve_C1)

D0, SIG = 0.5, 0.6          # D_R = D0 + sigma^2 pi/2 = 1.065 (a = 1)
X = np.arange(0.0, 200.0)   # lattice points x = n a


def test_CFC_matches_numerical_solution_of_C1():
    # CFC is the large-t asymptote; the observed relative deviation from the
    # direct solution of C1 is 0.0147/t (1.5e-4 at t = 100) from the finite-
    # Lambda terms in Ctilde(E).  Time stepping (rel_dt = 1e-2, second
    # order) and k quadrature (512 GL nodes) contribute < 1e-6.
    # Tolerances: < 0.05/t, and a 4x larger t reduces it by 3..5 (1/t law).
    sol = solve_C1([100.0, 400.0], X, D0, SIG, overload="random", n_k=512)
    errs = []
    for B_num, t in zip(sol.B, sol.t):
        B = B_random_overload(X, t, D0, SIG)
        err = np.abs(B_num - B)[1:].max() / B[1:].max()
        assert err < 0.05 / t
        errs.append(err)
    assert 3 < errs[0] / errs[1] < 5
    # B(0,t) = 0: rounding in the numerical C(0) - C(x=0)
    assert np.abs(sol.B[:, 0]).max() < 1e-15 and B_random_overload(0.0, 10.0, D0, SIG) == 0


def test_a0_and_b0_are_large_t_limits_of_Ctilde():
    # Ctilde(t) sqrt(t) -> a0 (random) and Ctilde -> b0 (constant overload);
    # corrections O(1/t) and O(t^-1/2) respectively (observed 3e-5 and 2e-3
    # at t = 400).  Tolerances 1e-3 and 0.1/sqrt(t).  a0 carries A0^2 (the
    # printed A0 is a misprint: B scales as the square of the load).
    t = 400.0
    r = solve_C1([t], X[:2], D0, SIG, overload="random", amplitude=2.0, n_k=512)
    assert r.Ctilde[0] * np.sqrt(t) == pytest.approx(
        a0_random_overload(D0, SIG, A0=2.0), rel=1e-3)
    c = solve_C1([t], X[:2], D0, SIG, overload="constant", amplitude=2.0, n_k=512)
    assert c.Ctilde[0] == pytest.approx(b0_constant_overload(D0, SIG, B0=2.0),
                                        rel=0.1 / np.sqrt(t))


def test_CSC_matches_numerical_solution_of_C1():
    # Constant overload (C(k,0) = B0^2 delta(k), the paper's convention):
    # observed deviation 0.04/sqrt(t) (Ctilde -> b0 only as t^-1/2).
    # Tolerance < 0.1/sqrt(t), and a 4x larger t halves it (1.7..2.3).
    sol = solve_C1([100.0, 400.0], X, D0, SIG, overload="constant", n_k=512)
    errs = []
    for B_num, t in zip(sol.B, sol.t):
        B = B_constant_overload(X, t, D0, SIG)
        err = np.abs(B_num - B)[1:].max() / B[1:].max()
        assert err < 0.1 / np.sqrt(t)
        errs.append(err)
    assert 1.7 < errs[0] / errs[1] < 2.3


def _renorm():
    return renormalised(0.6, 0.3 * sigma_c(0.6))


def test_Cohv_matches_inverse_fourier_of_cos2_spectrum():
    # C(k,t) = A0^2 cos^2(c_R k t) e^{-2 gamma k^2 t}; numerical inverse FT by
    # composite GL up to k = sqrt(20/(gamma t)) (truncation e^-40); error at
    # rounding level.  Tolerance 1e-10 of max B.
    p = _renorm()
    t, A0 = 150.0, 1.3
    x = np.linspace(0, 3 * p.c_R * t, 301)
    x0, w0 = np.polynomial.legendre.leggauss(20)
    kmax = np.sqrt(20 / (p.gamma * t))
    e = np.linspace(0, kmax, 401)
    k = ((e[1:] + e[:-1])[:, None] / 2 + np.diff(e)[:, None] / 2 * x0).ravel()
    w = (np.diff(e)[:, None] / 2 * w0).ravel()
    Ck = A0**2 * np.cos(p.c_R * k * t) ** 2 * np.exp(-2 * p.gamma * k**2 * t)
    Cx = np.cos(np.outer(x, k)) @ (w * Ck) / np.pi
    B = B_tensorial_2d(x, t, p.c_R, p.gamma, A0)
    assert np.abs((Cx[0] - Cx) - B).max() < 1e-10 * B.max()
    # second peak of C (dip of B) at x = 2 c_R t
    i = np.argmin(np.where(x > p.c_R * t, B, np.inf))
    assert x[i] == pytest.approx(2 * p.c_R * t, abs=x[1] - x[0])


def test_corr3D_matches_inverse_abel_transform_of_2d_projection():
    # Projection-slice: the line projection of the 3D C(r) has 1D Fourier
    # transform C(|k|), i.e. it is the 2D C(x) (three Gaussians of variance
    # 4 gamma t).  Inverse Abel: C(r) = -(1/pi) int_0^inf P'(sqrt(r^2+y^2)) /
    # sqrt(r^2+y^2) dy, by adaptive quad (epsabs 1e-12 relative to C ~ 1e-4).
    # Tolerance 1e-7 of C(0).
    p = _renorm()
    t, A0 = 80.0, 1.0
    v = 4 * p.gamma * t
    G = lambda x: np.exp(-x**2 / (2 * v)) / np.sqrt(2 * np.pi * v)
    dG = lambda x: -x / v * G(x)
    dP = lambda x: A0**2 / 2 * (dG(x) + 0.5 * (dG(x - 2 * p.c_R * t) + dG(x + 2 * p.c_R * t)))
    r = np.array([0.5, 5.0, 30.0, 0.9 * 2 * p.c_R * t, 2 * p.c_R * t, 1.2 * 2 * p.c_R * t])
    C = C_tensorial_3d(r, t, p.c_R, p.gamma, A0)
    ymax = 2 * p.c_R * t + 20 * np.sqrt(v)
    for ri, Ci in zip(r, C):
        f = lambda y: -dP(np.hypot(ri, y)) / (np.pi * np.hypot(ri, y))
        brk = [np.sqrt(max((2 * p.c_R * t) ** 2 - ri**2, 0.0))]
        ref = integrate.quad(f, 0, ymax, points=brk, limit=500, epsabs=1e-14)[0]
        assert Ci == pytest.approx(ref, abs=1e-7 * C_tensorial_3d([0.0], t, p.c_R, p.gamma)[0])


def test_corr3D_C0_closed_form_and_peak_near_2cRt():
    # B(0) = 0 checks the Dawson closed form of C(0,t) against the
    # quadrature of C_tensorial_3d (tolerance 1e-9 of C(0)); figure corr3D:
    # B has a local minimum (C a peak) near r = 2 c_R t, within the
    # diffusive width sqrt(8 gamma t).
    p = _renorm()
    t = 200.0
    C0 = C_tensorial_3d([0.0], t, p.c_R, p.gamma)[0]
    assert abs(B_tensorial_3d([0.0], t, p.c_R, p.gamma)[0]) < 1e-9 * C0
    r = np.linspace(1.2 * p.c_R * t, 3 * p.c_R * t, 721)
    B = B_tensorial_3d(r, t, p.c_R, p.gamma)
    rmin = r[np.argmin(B)]
    assert abs(rmin - 2 * p.c_R * t) < np.sqrt(8 * p.gamma * t)
    assert B[0] > B.min() and B[-1] > B.min()
