"""Average response of the random wave equation (sections 3 and 4).

Random symmetric model ``d_tt w = d_xx [c0^2 (1 + v) w]`` (eq. ``RW``) with
``<v v> = sigma^2 g_x g_t``, ``g~_x(k) = 1`` (so ``ell_x = a``), correlation
depth ``ell_t``; lattice spacing ``a`` and cutoff ``Lambda = pi / a``
(default a = 1).  ``c0sq`` = c0^2 (dimensionless, c0 = tan of the ray angle).
``t`` = depth, ``x`` horizontal; response functions are densities in x
(1/length) with ``int R dx = R(k=0) = 1``.

Reading of gamma (``ctes2``): the paper prints
``gamma = beta(k)/(2 k^2) = sigma^2 Lambda^3 ell_t^2 / 18``, but
``beta(k)/(2k^2)`` from eq. ``coeff2`` is ``c0^4 sigma^2 Lambda^3 ell_t^2 / 18``.
We use the latter (``printed=False``): it is the one consistent with the
critical value ``gamma = c0^2 ell_t / 3`` quoted after eq. ``Pvs`` (insert
``c0^2 sigma_c^2 Lambda^3 ell_t = 6``).
"""
from __future__ import annotations

from collections import namedtuple

import numpy as np
from scipy.special import wofz

from grainstress.theory._quad import gauss_legendre

__all__ = [
    "cR2", "beta_damping", "sigma_c", "alpha_dispersion", "gamma_damping",
    "renormalised", "Renormalised", "R_k", "R_x", "xi_pm", "R_shear_k",
    "R_shear_x", "lambda_critical", "gamma_critical", "R_critical_k",
    "R_critical_x", "mu_model_gamma", "mu_model_R_k", "mu_model_R_shear_k",
    "mu_model_R_x", "mu_model_R_shear_x", "eta_prime_R",
    "eta_prime_0_for_symmetric",
]


def _lam(a):
    return np.pi / a


# --------------------------------------------------------------------------
# Renormalised constants
# --------------------------------------------------------------------------
def cR2(k, c0sq, sigma, ell_t=1.0, a=1.0):
    """Eq. ``coeff1``: ``c_R^2(k) = c0^2 - c0^4 sigma^2 Lambda^3 ell_t/6 (1 - 3|k|/2Lambda)``.

    Small-k expansion (error O(k^2)); ``k`` array in 1/length.
    """
    L = _lam(a)
    return c0sq - c0sq**2 * sigma**2 * L**3 * ell_t / 6.0 * (1.0 - 1.5 * np.abs(k) / L)


def beta_damping(k, c0sq, sigma, ell_t=1.0, a=1.0):
    """Eq. ``coeff2``: damping ``beta(k) = c0^4 sigma^2 k^2 Lambda^3 ell_t^2 / 9``.

    The coefficient of E in ``H^{-1} = E^2 + beta E + c_R^2 k^2``; not the
    tail exponent (``scalar.beta_tail``).  Units 1/length.
    """
    return c0sq**2 * sigma**2 * np.asarray(k, float) ** 2 * _lam(a) ** 3 * ell_t**2 / 9.0


def sigma_c(c0sq, ell_t=1.0, a=1.0):
    """Critical disorder where ``c_R(k=0) = 0``: ``sqrt(6 / (c0^2 Lambda^3 ell_t))``.

    With ``Lambda = pi/a``, a = ell_t = ell_x = 1 and c0^2 = 0.6 this is
    0.568, the footnote's "sigma_c ~ 0.57" (Lambda = 1 or 2 pi would give
    3.16 or 0.20).

    >>> round(sigma_c(0.6), 4)
    0.5679
    """
    return float(np.sqrt(6.0 / (c0sq * _lam(a) ** 3 * ell_t)))


def alpha_dispersion(c0sq, sigma, ell_t=1.0, a=1.0):
    """Eq. ``ctes1``: ``alpha = 3/(4 Lambda) (c0^2 / c_R^2 - 1)``, c_R = c_R(k=0).

    Sign set by ``g~_x(Lambda) > 0``; weak disorder only (``sigma < sigma_c``).
    """
    c2 = cR2(0.0, c0sq, sigma, ell_t, a)
    return 3.0 / (4.0 * _lam(a)) * (c0sq / c2 - 1.0)


def gamma_damping(c0sq, sigma, ell_t=1.0, a=1.0, printed=False):
    """Eq. ``ctes2``: ``gamma = beta(k) / (2 k^2) = c0^4 sigma^2 Lambda^3 ell_t^2 / 18``.

    ``printed=True`` returns the expression as printed, without ``c0^4``
    (see the module docstring for why it is not the default).
    """
    pre = 1.0 if printed else c0sq**2
    return pre * sigma**2 * _lam(a) ** 3 * ell_t**2 / 18.0


Renormalised = namedtuple("Renormalised", "c_R alpha gamma")


def renormalised(c0sq, sigma, ell_t=1.0, a=1.0, printed_gamma=False):
    """``(c_R, alpha, gamma)`` of eqs. ``coeff1``, ``ctes1``, ``ctes2`` (weak disorder)."""
    c2 = cR2(0.0, c0sq, sigma, ell_t, a)
    if c2 <= 0:
        raise ValueError("sigma >= sigma_c: no real c_R (use the critical forms)")
    return Renormalised(float(np.sqrt(c2)), float(alpha_dispersion(c0sq, sigma, ell_t, a)),
                        float(gamma_damping(c0sq, sigma, ell_t, a, printed_gamma)))


# --------------------------------------------------------------------------
# Weak disorder response
# --------------------------------------------------------------------------
def R_k(k, t, c_R, alpha, gamma):
    """Eq. ``R``: ``cos[c_R k t (1 + alpha |k|)] exp(-gamma k^2 t) theta(t)``.

    Small-k, large-t form; ``k``, ``t`` broadcast.
    """
    k = np.asarray(k, float)
    t = np.asarray(t, float)
    val = np.cos(c_R * k * t * (1 + alpha * np.abs(k))) * np.exp(-gamma * k**2 * t)
    return np.where(t > 0, val, 0.0)


def xi_pm(x, t, c_R, alpha, gamma):
    """Eq. ``xipm``: ``xi_+-(x,t) = (x +- c_R t) / sqrt(4 |gamma_hat| t)``,
    ``gamma_hat = gamma - i c_R alpha``.  Returns ``(xi_plus, xi_minus)``."""
    s = np.sqrt(4.0 * abs(gamma - 1j * c_R * alpha) * np.asarray(t, float))
    x = np.asarray(x, float)
    return (x + c_R * t) / s, (x - c_R * t) / s


def _wpair(x, t, c_R, alpha, gamma):
    gh = gamma - 1j * c_R * alpha
    sq = np.sqrt(gh * t)                      # principal root, Re > 0
    z1 = (x + c_R * t) / (2 * sq)
    z2 = (c_R * t - x) / (2 * sq)
    return wofz(z1), wofz(z2), 4.0 * np.sqrt(np.pi) * sq


def R_x(x, t, c_R, alpha, gamma):
    """Eq. ``Gvw``: real-space response, the exact inverse Fourier transform
    (over all k) of eq. ``R``.

    ``R = Re[(w(z1) + w(z2)) / (4 sqrt(pi gamma_hat t))]``, ``w`` the Faddeeva
    function (``scipy.special.wofz``), ``z1 = (x + c_R t)/(2 sqrt(gamma_hat t))``,
    ``z2 = (c_R t - x)/(2 sqrt(gamma_hat t))``.  Identical to the printed form
    with ``b = exp(i arg gamma_hat)``, ``xi_pm`` and
    ``e^{-z^2}[1 - Phi(-i z)] = w(z)``: the first term is
    ``w(xi_+/sqrt b)/sqrt b``; the second, ``sqrt(b) w(sqrt(b) xi_-)``, has the
    same real part as ``w(-xi_-/sqrt b)/sqrt b``.  For alpha > 0 the peaks'
    long tails point inwards and R < 0 just outside them (near
    ``xi_- ~ 2`` on the right, figure ``Gwdfig``).  Scalar ``t > 0``.
    """
    x = np.asarray(x, float)
    w1, w2, den = _wpair(x, t, c_R, alpha, gamma)
    return np.real((w1 + w2) / den)


def R_shear_k(k, t, c_R, alpha, gamma):
    """Eq. ``R'``: ``R_s(k,t) = -i c_R sin[c_R k t (1+alpha|k|)] e^{-gamma k^2 t}``.

    Leading small-k form of ``i k R_s = delta(t) - d_t R`` (eq. ``equi1``).
    Complex array.
    """
    k = np.asarray(k, float)
    val = -1j * c_R * np.sin(c_R * k * t * (1 + alpha * np.abs(k))) * np.exp(-gamma * k**2 * t)
    return np.where(np.asarray(t) > 0, val, 0.0)


def R_shear_x(x, t, c_R, alpha, gamma):
    """Inverse Fourier transform of eq. ``R'``, odd in x:
    ``R_s(x,t) = c_R Re[(w(z2) - w(z1)) / (4 sqrt(pi gamma_hat t))]`` (notation of
    :func:`R_x`); for alpha = 0 it is ``c_R/2 [G(x - c_R t) - G(x + c_R t)]``."""
    x = np.asarray(x, float)
    w1, w2, den = _wpair(x, t, c_R, alpha, gamma)
    return c_R * np.real((w2 - w1) / den)


# --------------------------------------------------------------------------
# Critical disorder, sigma = sigma_c
# --------------------------------------------------------------------------
def lambda_critical(c0sq, a=1.0):
    """``lambda = c0 sqrt(3 / (2 Lambda))`` (text after eq. ``Pvs``).

    Reading of the printed ``c0 sqrt(3/2 Lambda)``: at sigma_c,
    ``c_R^2(k) = 3 c0^2 |k| / (2 Lambda)`` so the frequency is
    ``c0 sqrt(3/(2 Lambda)) |k|^{3/2}``.
    """
    return float(np.sqrt(c0sq * 3.0 / (2.0 * _lam(a))))


def gamma_critical(c0sq, ell_t=1.0):
    """``gamma = c0^2 ell_t / 3`` at sigma = sigma_c (text after eq. ``Pvs``)."""
    return c0sq * ell_t / 3.0


def R_critical_k(k, t, lam, gamma):
    """Eq. ``Pvs``: ``theta(t) cos(lam |k|^{3/2} t) exp(-gamma k^2 t)``."""
    k = np.abs(np.asarray(k, float))
    return np.where(np.asarray(t) > 0, np.cos(lam * k**1.5 * t) * np.exp(-gamma * k**2 * t), 0.0)


def R_critical_x(x, t, lam, gamma, n_k=None):
    """Real-space critical response (figure ``Gsdfig``), no closed form:
    ``(1/pi) int_0^kmax cos(k x) cos(lam k^{3/2} t) e^{-gamma k^2 t} dk`` by
    composite Gauss-Legendre, ``kmax = sqrt(40/(gamma t))`` (truncation
    < e^-40).  Scaling variable ``xi = x / (lam t^{2/3})`` (eq. ``xi``).
    ``x`` array, scalar t."""
    x = np.atleast_1d(np.asarray(x, float))
    kmax = np.sqrt(40.0 / (gamma * t))
    if n_k is None:
        n_k = int(400 + 4 * kmax * (np.abs(x).max() + lam * t * np.sqrt(kmax)))
    k, wk = gauss_legendre(0.0, kmax, n_k)
    wk = wk * R_critical_k(k, t, lam, gamma) / np.pi
    return np.cos(np.outer(x, k)) @ wk


# --------------------------------------------------------------------------
# Section 4: generalised wave equations
# --------------------------------------------------------------------------
def mu_model_gamma(c0sq, sigma, a=1.0):
    """Width of the mu-models (eq. ``cas1et4``): ``gamma = c0^2 Lambda sigma^2 / 4``."""
    return c0sq * _lam(a) * sigma**2 / 4.0


def mu_model_R_k(k, t, c0, gamma):
    """Eq. ``cas1et4``: ``cos(c0 k t) e^{-gamma k^2 t} theta(t)`` (cone not renormalised)."""
    return R_k(k, t, c0, 0.0, gamma)


def mu_model_R_shear_k(k, t, c0, gamma):
    """Eq. ``cas1et4'``: ``-i c0 sin(c0 k t) e^{-gamma k^2 t} theta(t)``."""
    return R_shear_k(k, t, c0, 0.0, gamma)


def mu_model_R_x(x, t, c0, gamma):
    """Real space of eq. ``cas1et4``: two Gaussians of variance 2 gamma t at x = +-c0 t."""
    g = lambda y: np.exp(-y**2 / (4 * gamma * t)) / np.sqrt(4 * np.pi * gamma * t)
    x = np.asarray(x, float)
    return 0.5 * (g(x - c0 * t) + g(x + c0 * t))


def mu_model_R_shear_x(x, t, c0, gamma):
    """Real space of eq. ``cas1et4'``: ``c0/2 [G(x - c0 t) - G(x + c0 t)]``."""
    g = lambda y: np.exp(-y**2 / (4 * gamma * t)) / np.sqrt(4 * np.pi * gamma * t)
    x = np.asarray(x, float)
    return 0.5 * c0 * (g(x - c0 * t) - g(x + c0 * t))


def eta_prime_R(eta0, c0sq, sigma, ell_t=1.0, a=1.0):
    """Renormalised eta' for random eta' (unlabelled eq. before ``cas1et4``):
    ``eta'_R = eta'_0 (1 - c0^2 eta'_0 sigma^2 Lambda^3 ell_t / 6)``."""
    return eta0 * (1.0 - c0sq * eta0 * sigma**2 * _lam(a) ** 3 * ell_t / 6.0)


def eta_prime_0_for_symmetric(c0sq, sigma, ell_t=1.0, a=1.0):
    """Bare ``eta'_0`` giving ``eta'_R = 1`` (zero torque), or nan if none.

    Root of ``kap eta^2 - eta + 1 = 0``, ``kap = c0^2 sigma^2 Lambda^3 ell_t/6``,
    on the branch continuous with ``eta'_0 = 1`` at sigma = 0:
    ``(1 - sqrt(1 - 4 kap)) / (2 kap)``.  No real root for ``kap > 1/4``,
    i.e. ``sigma^2 > 3 / (2 c0^2 Lambda^3 ell_t)`` ("beyond a certain value").
    """
    kap = c0sq * sigma**2 * _lam(a) ** 3 * ell_t / 6.0
    if kap == 0:
        return 1.0
    disc = 1.0 - 4.0 * kap
    return float((1.0 - np.sqrt(disc)) / (2.0 * kap)) if disc >= 0 else float("nan")
