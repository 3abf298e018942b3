"""Double-scalar histograms, eqs. his1-his4 (section 5.1)."""
import numpy as np
import pytest
from scipy import integrate

from grainstress.theory import P_sxz, P_szz, his3, his4, pstar_pdf

S = np.linspace(-8, 8, 1601)


def test_his3_his4_are_N2_defaults_of_his1_his2():
    # defaults: N = 2, <w> = 2 (eq. exptail with W = 1); closed forms agree
    # to rounding (Bessel K_{3/2} is elementary).  Tolerance 1e-12.
    assert np.allclose(P_szz(S), his3(S), rtol=1e-12, atol=1e-300)
    assert np.allclose(P_sxz(S), his4(S), rtol=1e-12, atol=1e-300)


@pytest.mark.parametrize("N", [1, 2, 3, 4])
def test_his1_his2_match_numerical_convolution_of_pstar(N):
    # Independent route: convolve P* (Gamma(N), mean mean_w) by adaptive
    # quad (error < 1e-10):  P(s_zz) = 2 int P*(w) P*(2s - w) dw,
    # P(s_xz) = 2 int P*(w) P*(w - 2s) dw.  Tolerance 1e-8.
    mean_w = 2.0
    P = lambda w: pstar_pdf(np.asarray(w) / mean_w, N) / mean_w
    for s in (0.05, 0.4, 1.0, 2.5, 5.0):
        ref = 2 * integrate.quad(lambda w: P(w) * P(2 * s - w), 0, 2 * s)[0]
        assert P_szz(s, N, mean_w) == pytest.approx(ref, abs=1e-8)
    for s in (-3.0, -0.5, 0.0, 0.3, 1.7):
        lo = max(0.0, 2 * s)
        ref = 2 * integrate.quad(lambda w: P(w) * P(w - 2 * s), lo, np.inf)[0]
        assert P_sxz(s, N, mean_w) == pytest.approx(ref, abs=1e-8)


@pytest.mark.parametrize("N", [2, 3])
def test_his3_his4_normalised_mean_and_halved_relative_variance(N):
    # quadrature (quad, error < 1e-10): normalisation 1, <s_zz> = <w>,
    # relative variance 1/(2N) ("variance reduced by a factor 2"),
    # <s_xz> = 0, <s_xz^2> = Var(w)/2.  Tolerance 1e-9.
    mw = 2.0
    m = [integrate.quad(lambda s: s**j * P_szz(s, N, mw), 0, np.inf)[0] for j in range(3)]
    assert m[0] == pytest.approx(1, abs=1e-9)
    assert m[1] == pytest.approx(mw, abs=1e-9)
    assert m[2] / m[1] ** 2 - 1 == pytest.approx(1 / (2 * N), abs=1e-9)
    x = [integrate.quad(lambda s: s**j * P_sxz(s, N, mw), -np.inf, np.inf)[0] for j in range(3)]
    assert x[0] == pytest.approx(1, abs=1e-9)
    assert x[1] == pytest.approx(0, abs=1e-9)
    assert x[2] == pytest.approx(mw**2 / N / 2, abs=1e-9)


def test_his_reading_sum_and_difference_of_mean_one_weights():
    # Reading (b) of the normalisation: s_zz = w1 + w2 and s_xz = w1 - w2
    # with <w> = 1 (P* = 4u e^-2u) reproduce his3/his4 as printed.
    # Convolutions by adaptive quad (error < 1e-10); tolerance 1e-8.
    for s in (0.1, 0.8, 2.0, 4.0):
        ref = integrate.quad(lambda w: pstar_pdf(w, 2) * pstar_pdf(s - w, 2), 0, s)[0]
        assert his3(s) == pytest.approx(ref, abs=1e-8)
    for s in (-2.0, -0.3, 0.0, 0.6, 3.0):
        ref = integrate.quad(lambda w: pstar_pdf(w, 2) * pstar_pdf(w - s, 2),
                             max(0.0, s), np.inf)[0]
        assert his4(s) == pytest.approx(ref, abs=1e-8)
