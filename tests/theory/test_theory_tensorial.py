"""Sections 3-4: renormalised constants and average responses.

Independent evaluations: root finding for sigma_c, numerical inverse Fourier
transforms (composite Gauss-Legendre written out here, or scipy quad) of the
k-space forms, and a literal transcription of the printed eq. Gvw with
scipy.special.erf of complex argument.
"""
import numpy as np
import pytest
from scipy import integrate, optimize
from scipy.special import erf

from grainstress.theory import (R_critical_k, R_critical_x, R_k, R_shear_k,
                                R_shear_x, R_x, beta_damping, cR2,
                                eta_prime_0_for_symmetric, eta_prime_R,
                                gamma_critical, gamma_damping,
                                lambda_critical, mu_model_gamma,
                                mu_model_R_k, mu_model_R_shear_k,
                                mu_model_R_shear_x, mu_model_R_x,
                                renormalised, sigma_c, xi_pm)

C0SQ = 0.6             # footnote: c0^2 = 0.6 (phi = 30 deg), ell_t = ell_x = a = 1


def inverse_ft(fk, x, kmax, n=20000, odd=False):
    """(1/pi) int_0^kmax {cos,sin}(k x) f(k) dk by composite 20-point GL;
    for these Gaussian-damped integrands the error is ~1e-14."""
    x0, w0 = np.polynomial.legendre.leggauss(20)
    e = np.linspace(0, kmax, n // 20 + 1)
    k = ((e[1:] + e[:-1])[:, None] / 2 + np.diff(e)[:, None] / 2 * x0).ravel()
    w = (np.diff(e)[:, None] / 2 * w0).ravel()
    trig = np.sin if odd else np.cos
    return trig(np.outer(x, k)) @ (w * fk(k)) / np.pi


def test_sigma_c_root_of_coeff1_is_057_for_Lambda_pi():
    # Numeric root (brentq, xtol 1e-14) of c_R^2(k=0; sigma) = 0.  The paper
    # quotes 0.57 to two digits -> tolerance 0.005 (rounding of the quote).
    root = optimize.brentq(lambda s: cR2(0.0, C0SQ, s), 0.01, 5.0, xtol=1e-14)
    assert root == pytest.approx(sigma_c(C0SQ), rel=1e-10)
    assert root == pytest.approx(0.57, abs=0.005)
    # other readings of Lambda do not reproduce the quote
    for Lam in (1.0, 2 * np.pi):
        alt = np.sqrt(6.0 / (C0SQ * Lam**3))
        assert abs(alt - 0.57) > 0.1


def test_coeff2_ctes2_gamma_is_beta_over_2k2_and_matches_Pvs():
    # ctes2: gamma = beta(k)/(2k^2) (exact algebra, rounding only), and at
    # sigma = sigma_c it equals the critical gamma = c0^2 ell_t/3 of Pvs,
    # which the printed form without c0^4 does not (it gives ell_t/(3 c0^2)).
    s = 0.3
    k = np.array([0.01, 0.1])
    assert np.allclose(beta_damping(k, C0SQ, s) / (2 * k**2),
                       gamma_damping(C0SQ, s), rtol=1e-13)
    sc = sigma_c(C0SQ)
    assert gamma_damping(C0SQ, sc) == pytest.approx(gamma_critical(C0SQ), rel=1e-13)
    assert gamma_damping(C0SQ, sc, printed=True) == pytest.approx(1 / (3 * C0SQ), rel=1e-13)


def test_Pvs_lambda_from_coeff1_at_sigma_c():
    # At sigma_c, c_R^2(k) k^2 = lambda^2 |k|^3 (coeff1); rounding only.
    k = np.array([0.05, 0.2, 0.5])
    c2 = cR2(k, C0SQ, sigma_c(C0SQ))
    assert np.allclose(np.sqrt(c2) * k, lambda_critical(C0SQ) * k**1.5, rtol=1e-12)


def test_ctes1_alpha_and_renormalised_cone():
    s = 0.32 * sigma_c(C0SQ)
    p = renormalised(C0SQ, s)
    assert p.c_R**2 == pytest.approx(C0SQ * (1 - 0.32**2), rel=1e-12)
    assert p.alpha == pytest.approx(3 / (4 * np.pi) * (C0SQ / p.c_R**2 - 1), rel=1e-12)
    with pytest.raises(ValueError):
        renormalised(C0SQ, 1.01 * sigma_c(C0SQ))


@pytest.mark.parametrize("t", [50.0, 400.0])
def test_Gvw_matches_inverse_fourier_of_R(t):
    # closed form (Faddeeva) vs numerical inverse FT of eq. R over
    # k in [0, sqrt(40/(gamma t))] (truncation e^-40).  GL error ~1e-14;
    # wofz relative accuracy ~1e-13.  Tolerance 1e-10 of the peak height.
    p = renormalised(C0SQ, 0.32 * sigma_c(C0SQ))
    x = np.linspace(-1.5 * p.c_R * t, 1.5 * p.c_R * t, 301)
    num = inverse_ft(lambda k: R_k(k, t, *p), x, np.sqrt(40 / (p.gamma * t)))
    ana = R_x(x, t, *p)
    assert np.abs(num - ana).max() < 1e-10 * np.abs(ana).max()


def test_Gvw_equals_printed_form_with_b_and_xi():
    # Literal transcription of eq. Gvw: b = exp(i arg gamma_hat), xi_pm of
    # eq. xipm, Phi = erf of complex argument.  The erf form overflows for
    # |xi| >~ 20, so a short depth t = 3 keeps |xi_pm| < 10 on the whole
    # window (both peaks and the centre).  Observed agreement 1e-15;
    # tolerance 1e-11 (erf round-off grows like e^{|xi|^2 sin|arg b|}).
    p = renormalised(C0SQ, 0.32 * sigma_c(C0SQ))
    t = 3.0
    gh = p.gamma - 1j * p.c_R * p.alpha
    b = np.exp(1j * np.angle(gh))
    x = np.linspace(-1.5 * p.c_R * t, 1.5 * p.c_R * t, 61)
    xp, xm = xi_pm(x, t, *p)
    sb = np.sqrt(b)
    br = (np.exp(-xp**2 / b) / sb * (1 - erf(-1j * xp / sb))
          + sb * np.exp(-b * xm**2) * (1 - erf(-1j * sb * xm)))
    printed = np.real(br) / (2 * np.sqrt(4 * np.pi * abs(gh) * t))
    ana = R_x(x, t, *p)
    assert np.abs(printed - ana).max() < 1e-11 * np.abs(ana).max()


def test_Gwdfig_response_negative_near_xi_minus_2():
    # Figure Gwdfig: sigma/sigma_c = 0.32, c0^2 = 0.6; rescaled right-hand
    # peak 2 sqrt(4 pi |gamma_hat| t) R vs xi_-: positive at the peak,
    # negative around xi_- = 2 (observed: crosses zero at 1.58, minimum
    # -0.125 at 1.93).  The statement is qualitative; we check the sign on
    # [1.8, 2.2] and positivity on [-1, 1].  Large t (left peak negligible).
    p = renormalised(C0SQ, 0.32 * sigma_c(C0SQ))
    t = 1e4
    s = np.sqrt(4 * abs(p.gamma - 1j * p.c_R * p.alpha) * t)
    xi = np.linspace(-1, 3, 401)
    f = 2 * np.sqrt(np.pi) * s * R_x(p.c_R * t + s * xi, t, *p)
    assert np.all(f[xi <= 1] > 0)
    assert np.all(f[(xi >= 1.8) & (xi <= 2.2)] < 0)
    assert 1.7 < xi[np.argmin(f)] < 2.2
    assert f.min() < -0.05


def test_R_prime_shear_matches_inverse_fourier_and_is_odd():
    # R_s(x) = (1/pi) int_0^inf sin(kx) [i R_s(k)] dk; tolerance as above.
    p = renormalised(C0SQ, 0.2 * sigma_c(C0SQ))
    t = 200.0
    x = np.linspace(-1.5 * p.c_R * t, 1.5 * p.c_R * t, 201)
    num = inverse_ft(lambda k: np.real(1j * R_shear_k(k, t, *p)), x,
                     np.sqrt(40 / (p.gamma * t)), odd=True)
    ana = R_shear_x(x, t, *p)
    assert np.abs(num - ana).max() < 1e-10 * np.abs(ana).max()
    assert np.allclose(R_shear_x(-x, t, *p), -ana, atol=1e-14)


def test_R_prime_is_equi1_at_leading_order():
    # ik R_s = -d_t R (t > 0) holds up to the O(k^2) terms R' drops:
    # -d_t R/(ik) - R_s = -i [c_R alpha |k| sin + gamma k cos] e^{-gamma k^2 t}.
    # Finite difference in t (h = 1e-4 t, error ~1e-8): check that identity.
    p = renormalised(C0SQ, 0.3 * sigma_c(C0SQ))
    t, h = 100.0, 1e-2
    k = np.linspace(0.01, 0.3, 30)
    dR = (R_k(k, t + h, *p) - R_k(k, t - h, *p)) / (2 * h)
    th = p.c_R * k * t * (1 + p.alpha * k)
    resid = -dR / (1j * k) - R_shear_k(k, t, *p)
    pred = -1j * (p.c_R * p.alpha * k * np.sin(th) + p.gamma * k * np.cos(th)) \
        * np.exp(-p.gamma * k**2 * t)
    assert np.allclose(resid, pred, atol=1e-6)


def test_Pvs_critical_response_matches_quad_and_is_normalised():
    # R_critical_x (composite GL) vs scipy quad (limit 400, epsabs 1e-12)
    # at a few x; tolerance 1e-9.  Normalisation: R(k=0) = 1; the x-sum on
    # |xi| < 40 misses the |x|^-5/2 tails (~1e-4).  Tolerance 1e-3.  Figure
    # Gsdfig: the response becomes negative for some xi.
    lam, g = lambda_critical(C0SQ), gamma_critical(C0SQ)
    t = 300.0
    sc = lam * t ** (2 / 3)
    kmax = np.sqrt(40 / (g * t))
    for x in (0.0, 0.7 * sc, 2.0 * sc):
        ref = integrate.quad(lambda k: np.cos(k * x) * R_critical_k(k, t, lam, g) / np.pi,
                             0, kmax, limit=400, epsabs=1e-12)[0]
        assert R_critical_x([x], t, lam, g)[0] == pytest.approx(ref, abs=1e-9)
    x = np.linspace(-40 * sc, 40 * sc, 8001)
    R = R_critical_x(x, t, lam, g)
    assert np.trapezoid(R, x) == pytest.approx(1.0, abs=1e-3)
    assert R.min() < -1e-3 * R.max()
    assert np.allclose(R, R[::-1], atol=1e-14)


def test_cas1et4_mu_model_gaussian_pair_and_shear():
    # mu-models: gamma = c0^2 Lambda sigma^2/4, cone not renormalised; real
    # space vs numerical inverse FT (tolerance 1e-10 of the peak).
    c0 = np.sqrt(C0SQ)
    g = mu_model_gamma(C0SQ, 0.3)
    assert g == pytest.approx(C0SQ * np.pi * 0.09 / 4, rel=1e-14)
    t = 150.0
    x = np.linspace(-1.5 * c0 * t, 1.5 * c0 * t, 201)
    km = np.sqrt(40 / (g * t))
    R = mu_model_R_x(x, t, c0, g)
    assert np.abs(inverse_ft(lambda k: mu_model_R_k(k, t, c0, g), x, km) - R).max() < 1e-10 * R.max()
    Rs = mu_model_R_shear_x(x, t, c0, g)
    num = inverse_ft(lambda k: np.real(1j * mu_model_R_shear_k(k, t, c0, g)), x, km, odd=True)
    assert np.abs(num - Rs).max() < 1e-10 * Rs.max()
    # and the general forms with alpha = 0 coincide (rounding)
    assert np.allclose(R_x(x, t, c0, 0.0, g), R, rtol=1e-10, atol=1e-16)


def test_eta_prime_R_zero_torque_condition():
    # eta'_R(eta'_0) = 1 on the returned root (rounding); no root beyond
    # sigma^2 = 3/(2 c0^2 Lambda^3 ell_t).
    for s in (0.05, 0.15, 0.25):
        e0 = eta_prime_0_for_symmetric(C0SQ, s)
        assert eta_prime_R(e0, C0SQ, s) == pytest.approx(1.0, rel=1e-12)
    smax = np.sqrt(3 / (2 * C0SQ * np.pi**3))
    assert not np.isnan(eta_prime_0_for_symmetric(C0SQ, 0.999 * smax))
    assert np.isnan(eta_prime_0_for_symmetric(C0SQ, 1.001 * smax))
