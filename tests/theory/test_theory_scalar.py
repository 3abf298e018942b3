"""Section 2 (scalar q-model): densities, exponents, response kernels.

Each test compares a closed form of grainstress.theory with an independent
evaluation (quadrature, exact sums, a small Monte Carlo, or a numerical
fixed point).  Tolerances are stated next to each assertion.
"""
import numpy as np
import pytest
from scipy import integrate, stats

from grainstress.theory import (D_R, G0, alpha_binary_q, alpha_small_w,
                                beta_tail, lattice_D0, lattice_G0,
                                lattice_G0_edgeworth, mean_field_fixed_point,
                                mean_field_log_mgf, mean_field_population,
                                pstar_exptail, pstar_logpdf, pstar_pdf)


@pytest.mark.parametrize("N", [1, 2, 3, 5, 1.5])
def test_exptail_gamma_density_mean_one_variance_one_over_N(N):
    # adaptive quadrature on [0, inf); quad's absolute error estimate is
    # < 1e-10 here, so 1e-9 is a quadrature tolerance.
    m0 = integrate.quad(lambda u: pstar_pdf(u, N), 0, np.inf)[0]
    m1 = integrate.quad(lambda u: u * pstar_pdf(u, N), 0, np.inf)[0]
    m2 = integrate.quad(lambda u: u * u * pstar_pdf(u, N), 0, np.inf)[0]
    assert m0 == pytest.approx(1.0, abs=1e-9)
    assert m1 == pytest.approx(1.0, abs=1e-9)
    assert m2 - m1**2 == pytest.approx(1.0 / N, abs=1e-9)


def test_exptail_literal_form_is_normalised_gamma2():
    # eq. exptail with 2W = <w>: P*(w) dw = P*(u) du with u = w/(2W).
    # Both sides are elementary functions: float rounding only (1e-14 rel).
    W = 0.7
    w = np.linspace(0, 20, 401)
    assert np.allclose(pstar_exptail(w, W), pstar_pdf(w / (2 * W), 2) / (2 * W),
                       rtol=1e-13, atol=0)
    u = np.linspace(0.01, 10, 50)
    assert np.allclose(np.exp(pstar_logpdf(u, 3)), pstar_pdf(u, 3), rtol=1e-13)
    assert np.allclose(pstar_pdf(u, 2), 4 * u * np.exp(-2 * u), rtol=1e-13)


@pytest.mark.parametrize("q_dist,N", [(stats.uniform(), 2), (stats.beta(1, 2), 3)])
def test_recu_grid_fixed_point_is_gamma_N(q_dist, N):
    # Uniform q on the simplex (marginal Beta(1, N-1)) -> Gamma(N, 1/N).
    # Grid discretisation error is O(du^2) with du = 12/1200 = 0.01; the
    # observed max error is ~3e-4 (density max ~0.74-0.8), tolerance 2e-3.
    u, p, it = mean_field_fixed_point(q_dist, N, u_max=12.0, n_u=1201, n_q=100)
    assert it < 400
    assert np.abs(p[1:] - pstar_pdf(u[1:], N)).max() < 2e-3


def test_recu_small_w_exponent_alpha_equals_1_minus_N_gamma():
    # rho(q) = Beta(g, g) ~ q^(g-1): P*(u) ~ u^(-alpha), alpha = 1 - N g = 0.4.
    # Population dynamics (independent of the formula); the CDF slope
    # d log F / d log u = 1 - alpha over u in [1e-4, 1e-2].  Monte-Carlo:
    # ~1e3 samples below 1e-4 -> ~3% on F -> ~0.01 on the slope; the
    # Gamma(0.6) curvature adds < 0.01.  Tolerance 0.03.
    g, N = 0.3, 2
    u = mean_field_population(lambda r, n: r.beta(g, g, n), N, n_pop=100_000,
                              n_iter=40, rng=1)
    F1, F2 = (u < 1e-4).mean(), (u < 1e-2).mean()
    slope = np.log(F2 / F1) / np.log(100.0)
    assert slope == pytest.approx(1.0 - alpha_small_w(N, g), abs=0.03)
    assert alpha_small_w(2, 1.0) == -1.0       # regular rho: P* ~ w^(N-1)


@pytest.mark.parametrize("q_max", [0.75, 0.9])
def test_beta_tail_matches_laplace_transform_of_recu(q_max):
    # The paper's argument: Laplace-transform eq. recu.  q uniform on
    # [1-q_max, q_max] (N = 2); iterate log M(s) = N log E_q M(q s) and fit
    # log M ~ s^kappa over s in [1e8, 1e10]; beta = kappa/(kappa-1) (Tauberian).
    # With q_max a quadrature node the growth is geometric, so the only
    # errors are the log-s interpolation and lower-order terms ~ log s/s^kappa
    # (observed < 1e-12).  Tolerance 1e-6.
    s = np.logspace(-3, 10, 300)
    L = mean_field_log_mgf(stats.uniform(1 - q_max, 2 * q_max - 1), s, N=2,
                           n_q=40, n_iter=250)
    sel = s > 1e8
    kappa = np.polyfit(np.log(s[sel]), np.log(L[sel]), 1)[0]
    assert kappa / (kappa - 1) == pytest.approx(beta_tail(2, q_max), abs=1e-6)


def test_beta_tail_matches_density_tail_of_recu_fixed_point():
    # Density-level check: the grid fixed point of eq. recu (direct
    # convolution keeps the tail down to 1e-300), q uniform on [0.25, 0.75],
    # beta_tail = log 2 / log 1.5 = 1.7095.  The local exponent
    # d log(-log P)/d log u approaches beta from above, slowly (pre-asymptotic
    # prefactors); it is insensitive to the grid (+-0.005 when du or n_q is
    # halved or doubled).  Observed 1.858, 1.768, 1.738 at u = 8, 16, 25.
    # Accept: decreasing, and within [beta - 0.01, beta + 0.05] at u = 25,
    # while an exponential tail (beta = 1) is excluded.
    u, p, _ = mean_field_fixed_point(stats.uniform(0.25, 0.5), 2, u_max=30.0,
                                     n_u=751, n_q=60, max_iter=80,
                                     conv="direct")
    sel = (u > 1) & (p > 0)
    lu, ll = np.log(u[sel]), np.log(-np.log(p[sel] / p.max()))
    slope = np.gradient(ll, lu)
    at = [slope[np.argmin(np.abs(u[sel] - U))] for U in (8.0, 16.0, 25.0)]
    b = beta_tail(2, 0.75)
    assert at[0] > at[1] > at[2]
    assert b - 0.01 < at[2] < b + 0.05


def test_beta_tail_limits():
    assert beta_tail(2, 1.0) == 1.0
    assert beta_tail(3, 1.0) == 1.0
    assert beta_tail(2, 0.5 + 1e-9) > 1e6   # -> inf as q_max -> 1/N
    with pytest.raises(ValueError):
        beta_tail(2, 0.4)


def test_binary_q_powerlaw_exponent_4_3():
    # q in {0, 1}: every grain rests on one random child (Scheidegger river
    # network).  Tiny independent simulation: periodic width 4096, rows
    # 256..1023 pooled (cutoff t^1.5 >= 4096 >> 256).  The CCDF slope
    # between w = 32 and 256 estimates 1 - 4/3; lattice corrections at these
    # w are ~0.005 and the statistical error ~0.005 (3e6 samples, correlated).
    # Tolerance 0.02.
    rng = np.random.default_rng(0)
    Lw = 4096
    w = np.ones(Lw)
    pooled = []
    for t in range(1024):
        w = 1 + np.bincount((np.arange(Lw) + rng.integers(0, 2, Lw)) % Lw,
                            weights=w, minlength=Lw)
        if t >= 256:
            pooled.append(w)
    h = np.concatenate(pooled)
    slope = np.log((h >= 256).mean() / (h >= 32).mean()) / np.log(8.0)
    assert 1 - slope == pytest.approx(alpha_binary_q(2), abs=0.02)


def test_realG0_normalised_with_variance_2D0t():
    # quadrature (quad abs error < 1e-10); tolerance 1e-9.
    D0, t = 0.3, 7.0
    m0 = integrate.quad(lambda x: G0(x, t, D0), -np.inf, np.inf)[0]
    m2 = integrate.quad(lambda x: x * x * G0(x, t, D0), -np.inf, np.inf)[0]
    assert m0 == pytest.approx(1.0, abs=1e-9)
    assert m2 == pytest.approx(2 * D0 * t, abs=1e-9)
    assert G0(0.0, -1.0, D0) == 0.0


@pytest.mark.parametrize("N", [2, 3, 4])
def test_lattice_G0_multinomial_moments(N):
    # exact sums of the pmf: float rounding only (1e-12).
    t = 37
    x = np.arange(-t * (N - 1) / 2, t * (N - 1) / 2 + 1)
    p = lattice_G0(N, t, x)
    assert p.min() >= 0
    assert p.sum() == pytest.approx(1.0, abs=1e-12)
    assert (x * p).sum() == pytest.approx(0.0, abs=1e-12)
    assert (x * x * p).sum() == pytest.approx(2 * lattice_D0(N) * t, rel=1e-12)
    assert lattice_G0(N, t, x + 0.25).max() == 0.0    # off-lattice sites


def test_lattice_G0_binomial_for_N2():
    # N = 2: steps +-1/2, x = m - t/2 with m ~ Binomial(t, 1/2).  Rounding only.
    t = 51
    m = np.arange(t + 1)
    assert np.allclose(lattice_G0(2, t, m - t / 2), stats.binom.pmf(m, t, 0.5),
                       rtol=1e-12, atol=1e-300)


@pytest.mark.parametrize("N", [2, 3, 4])
def test_lattice_G0_matches_realG0_at_large_t_with_edgeworth_correction(N):
    # Local limit theorem with D0 = (N^2-1)/24.  Known finite-size correction:
    # pmf - G0 = G0 kappa He4(z)/(24 t) + O(t^-5/2), largest at x = 0 where
    # it equals G0(0) * 3|kappa| / (24 t), kappa = -6(N^2+1)/(5(N^2-1)).
    # (i) max|pmf - G0| matches that prediction to 2% (the O(t^-5/2) remainder
    #     is < 1% of it at t = 400);
    # (ii) after the correction the error scales as t^-5/2: a 4x larger t
    #     reduces it by 4^2.5 = 32 (accepted range 25..40).
    kappa = -6 * (N * N + 1) / (5 * (N * N - 1))
    errs = []
    for t in (400, 1600):
        x = np.arange(-t * (N - 1) / 2, t * (N - 1) / 2 + 1)
        p = lattice_G0(N, t, x)
        g = G0(x, t, lattice_D0(N))
        pred = G0(0.0, t, lattice_D0(N)) * 3 * abs(kappa) / (24 * t)
        assert np.abs(p - g).max() == pytest.approx(pred, rel=0.02)
        errs.append(np.abs(p - lattice_G0_edgeworth(N, t, x)).max())
    assert 25 < errs[0] / errs[1] < 40


@pytest.mark.parametrize("N", [2, 3])
def test_Q2_average_response_of_random_q_lattice_is_fixed_q_kernel(N):
    # eq. Q2 (Ito): averaging the lattice Green function over independent
    # q's (uniform on the simplex) gives the fixed-q multinomial kernel.
    # Monte Carlo over R realisations; tolerance 5 standard errors per site.
    rng = np.random.default_rng(3)
    R, t = 20000, 12
    w = np.zeros((R, t * (N - 1) + 1))
    w[:, 0] = 1.0                       # index = sum of leg indices
    for row in range(t):
        q = rng.dirichlet(np.ones(N), size=(R, w.shape[1]))
        new = np.zeros_like(w)
        for leg in range(N):
            new[:, leg:] += (q[:, :, leg] * w)[:, : w.shape[1] - leg]
        w = new
    mean, se = w.mean(0), w.std(0) / np.sqrt(R)
    exact = lattice_G0(N, t, np.arange(w.shape[1]) - t * (N - 1) / 2)
    assert np.all(np.abs(mean - exact) <= 5 * se + 1e-15)


def test_Dchapeau_value():
    # D_R = D0 + sigma^2 Lambda / 2 with Lambda = pi/a; rounding only.
    assert D_R(0.1, 0.5, a=2.0) == pytest.approx(0.1 + 0.25 * np.pi / 4, rel=1e-14)
    assert lattice_D0(2) == pytest.approx(0.5**2 / 2)   # a^2/(2 tau), a = 1/2 column
