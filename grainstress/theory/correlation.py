"""Stress correlation functions: scalar (section 2) and tensorial (section 3).

``B(x, t) = C(0, t) - C(x, t) = <[w(x,t) - w(0,t)]^2> / 2`` for a packing of
massless grains (rho = 0) loaded at t = 0 by
  * a random overload, ``<w(x,0) w(x',0)> = A0^2 delta(x - x')``, or
  * a constant overload, ``C(k, 0) = B0^2 delta(k)`` (the paper's convention,
    i.e. ``C(x, 0) = B0^2 / (2 pi)``; a physical uniform load ``w = W0`` has
    ``B0^2 = 2 pi W0^2``).
Fourier conventions of eqs. ``fourier_rules1``-``fourier_rules2``: ``k`` in
``[-Lambda, Lambda]``, ``Lambda = pi / a``; on the lattice ``x = n a``.
``sigma``: rms of the noise (``g~_x = 1``); ``D0``: bare diffusion constant;
``D_R = D0 + sigma^2 Lambda / 2`` (eq. ``Dchapeau``).
"""
from __future__ import annotations

from collections import namedtuple

import numpy as np
from scipy.special import dawsn, erf, j0

from grainstress.theory._quad import gauss_legendre
from grainstress.theory.scalar import D_R as _D_R

__all__ = ["a0_random_overload", "b0_constant_overload", "B_random_overload",
           "B_constant_overload", "solve_C1", "C1Solution",
           "B_tensorial_2d", "C_tensorial_3d", "B_tensorial_3d"]


def _den(D0, DR):
    return D0 + DR * (np.pi - 1.0)


def a0_random_overload(D0, sigma, a=1.0, A0=1.0):
    """``Ctilde(t) = a0 / sqrt(t)`` at large t, random overload (text above ``CFC``).

    ``a0 = pi D_R / (D0 + D_R (pi - 1)) * A0^2 / sqrt(8 pi D_R)``.
    Reading: the paper prints ``A0`` (not ``A0^2``) in a0; ``Ctilde`` is
    quadratic in the load and eq. ``CFC`` only follows with ``A0^2``
    (re-derived from eq. ``C2``: ``Ctilde(E) = A0^2 J(E) / (1 - sigma^2 K(E))``
    with ``1 - sigma^2 Lambda/(2 pi D_R) = (D0 + D_R(pi-1))/(pi D_R)``).
    """
    DR = _D_R(D0, sigma, a)
    return np.pi * DR / _den(D0, DR) * A0**2 / np.sqrt(8.0 * np.pi * DR)


def b0_constant_overload(D0, sigma, a=1.0, B0=1.0):
    """``Ctilde(t) -> b0 = B0^2 D_R / (2 [D0 + D_R (pi - 1)])`` (text above ``CSC``)."""
    DR = _D_R(D0, sigma, a)
    return B0**2 * DR / (2.0 * _den(D0, DR))


def B_random_overload(x, t, D0, sigma, a=1.0, A0=1.0, DR=None):
    """Eq. ``CFC``: scalar-model ``B(x, t)`` under a random overload.

    ``B = A0^2/sqrt(8 pi D_R t) [1 - e^{-x^2/8D_R t}
    + pi sigma^2/(2 [D0 + D_R(pi-1)]) (1/a + |x|/(8 D_R t) e^{-x^2/8D_R t})]``
    for ``x != 0`` (the paper's "x >> a"; use lattice points x = n a) and
    ``B(0, t) = 0``.  Asymptotic in large t (corrections of relative order
    ``a / sqrt(D_R t)``).  ``x``, ``t`` broadcast; units of a, A0^2/length.
    ``DR`` overrides eq. ``Dchapeau``: ``DR=D0`` is the Itô reading (the
    discrete Chicago model, where eq. ``C1`` holds with D_R -> D0).
    """
    x = np.abs(np.asarray(x, dtype=float))
    t = np.asarray(t, dtype=float)
    DR = _D_R(D0, sigma, a) if DR is None else DR
    e = np.exp(-(x**2) / (8.0 * DR * t))
    f = np.pi * sigma**2 / (2.0 * _den(D0, DR))
    B = A0**2 / np.sqrt(8 * np.pi * DR * t) * (1 - e + f * (1 / a + x / (8 * DR * t) * e))
    return np.where(x == 0, 0.0, B)


def B_constant_overload(x, t, D0, sigma, a=1.0, B0=1.0, DR=None):
    """Eq. ``CSC``: scalar-model ``B(x, t)`` under a constant overload.

    ``B = sigma^2 B0^2 / (4 [D0 + D_R(pi-1)]) [1/a - (1 - e^{-x^2/8D_R t})
    / sqrt(8 pi D_R t)]`` for ``x != 0`` (lattice points), ``B(0,t) = 0``.
    Uses the paper's ``C(k,0) = B0^2 delta(k)`` convention (module doc).
    ``DR=D0`` gives the Itô reading (see :func:`B_random_overload`).
    """
    x = np.abs(np.asarray(x, dtype=float))
    t = np.asarray(t, dtype=float)
    DR = _D_R(D0, sigma, a) if DR is None else DR
    g = (1 - np.exp(-(x**2) / (8 * DR * t))) / np.sqrt(8 * np.pi * DR * t)
    B = sigma**2 * B0**2 / (4 * _den(D0, DR)) * (1 / a - g)
    return np.where(x == 0, 0.0, B)


C1Solution = namedtuple("C1Solution", "t x B Ctilde")
C1Solution.__doc__ = """Output of :func:`solve_C1`: t (n_t,), x (n_x,),
B (n_t, n_x) = C(0,t) - C(x,t), Ctilde (n_t,) = int dk/2pi C(k,t)."""


def solve_C1(t_out, x, D0, sigma, a=1.0, overload="random", amplitude=1.0,
             n_k=2048, rel_dt=0.01):
    """Direct numerical solution of eq. ``C1`` (equivalently ``C2``).

    ``(d_t + 2 D_R k^2) C(k,t) = sigma^2 k^2 Ctilde(t)``, k in [-Lambda, Lambda],
    with ``C(k,0) = A0^2`` (``overload="random"``, amplitude A0) or
    ``B0^2 delta(k)`` (``"constant"``, amplitude B0).  The free part is
    exact; the driven part ``S(k,t)`` is advanced with an exponential
    integrator, ``Ctilde`` linear within a step and solved implicitly (second
    order in dt; steps ``dt = max(rel_dt t, dt0)``); k-integrals by
    ``n_k``-point composite Gauss-Legendre on [0, Lambda].  ``x`` must be lattice points
    ``n a`` for B to be comparable with ``CFC``/``CSC`` (the k-flat part of C
    is a lattice delta).  Returns :class:`C1Solution`.
    """
    Lam = np.pi / a
    DR = _D_R(D0, sigma, a)
    k, wk = gauss_legendre(0.0, Lam, n_k)
    wk = wk / np.pi                        # int_{-L}^{L} dk/2pi -> sum wk
    x = np.asarray(x, dtype=float)
    t_out = np.atleast_1d(np.asarray(t_out, dtype=float))
    lam = 2.0 * DR * k**2
    if overload == "random":
        A2 = amplitude**2
        J = lambda t: A2 * (Lam / np.pi if t == 0 else
                            erf(Lam * np.sqrt(2 * DR * t)) / (2 * np.sqrt(2 * np.pi * DR * t)))
    elif overload == "constant":
        J = lambda t: amplitude**2 / (2 * np.pi)
    else:
        raise ValueError("overload must be 'random' or 'constant'")
    cosx = np.cos(np.outer(x, k))          # (n_x, n_k)
    S = np.zeros(k.size)
    t, Ct = 0.0, J(0.0)
    dt0 = 1e-3 / (DR * Lam**2)
    B = np.empty((t_out.size, x.size))
    Cts = np.empty(t_out.size)
    for idx in np.argsort(t_out):
        tf = t_out[idx]
        while t < tf:
            t1 = min(t + max(rel_dt * t, dt0), tf)
            dt = t1 - t
            z = lam * dt
            E = np.exp(-z)
            small = z < 1e-6
            zs = np.where(small, 1.0, z)
            phi0 = np.where(small, dt * (1 - z / 2), dt * (-np.expm1(-zs)) / zs)
            phib = np.where(small, dt * (0.5 - z / 6), dt * (zs + np.expm1(-zs)) / zs**2)
            src = sigma**2 * k**2
            S_known = E * S + src * (phi0 - phib) * Ct
            Ct1 = (J(t1) + wk @ S_known) / (1.0 - wk @ (src * phib))
            S = S_known + src * phib * Ct1
            t, Ct = t1, Ct1
        Ck = S.copy()
        if overload == "random":
            Ck += amplitude**2 * np.exp(-lam * t)
        Cx = cosx @ (wk * Ck)              # C(x,t); delta(k) part cancels in B
        C0 = wk @ Ck
        B[idx], Cts[idx] = C0 - Cx, Ct
    return C1Solution(t_out, x, B, Cts)


# --------------------------------------------------------------------------
# Tensorial (random symmetric model), weak disorder, random overload
# --------------------------------------------------------------------------
def B_tensorial_2d(x, t, c_R, gamma, A0=1.0):
    """Eq. ``Cohv``: tensorial ``B(x,t)`` in 2D, random overload.

    From the first term of eq. ``C2vect`` only,
    ``C(k,t) = A0^2 cos^2(c_R k t) e^{-2 gamma k^2 t}`` (dispersion alpha
    neglected, as in the paper):
    ``B = A0^2/(4 sqrt(8 pi gamma t)) [2 + 2 e^{-c_R^2 t/2gamma} - 2 e^{-x^2/8gamma t}
    - e^{-(x+2c_R t)^2/8gamma t} - e^{-(x-2c_R t)^2/8gamma t}]``.
    Peaks of C at x = 0 and x = +-2 c_R t.  ``c_R``, ``gamma`` from
    :func:`grainstress.theory.tensorial.renormalised` (or any values).
    """
    x = np.asarray(x, dtype=float)
    t = np.asarray(t, dtype=float)
    q = 8.0 * gamma * t
    br = (2 + 2 * np.exp(-c_R**2 * t / (2 * gamma)) - 2 * np.exp(-x**2 / q)
          - np.exp(-(x + 2 * c_R * t) ** 2 / q) - np.exp(-(x - 2 * c_R * t) ** 2 / q))
    return A0**2 / (4 * np.sqrt(np.pi * q)) * br


def C_tensorial_3d(r, t, c_R, gamma, A0=1.0, n_k=None):
    """3D analogue of ``Cohv`` (figure ``corr3D``): ``C(r, t)``, random overload.

    Reading (the paper shows only the figure): in 3D the horizontal wave
    vector is 2D and, with the secondary closure of footnote ``3D``, the
    average response is ``R(k,t) = cos(c_R |k| t) e^{-gamma k^2 t}``; with
    ``<w(r,0) w(r',0)> = A0^2 delta^2(r - r')`` and the second term of
    ``C2vect`` dropped, ``C(r,t) = A0^2/(2 pi) int_0^inf k J0(k r)
    cos^2(c_R k t) e^{-2 gamma k^2 t} dk`` (units A0^2/length^2).  The 3D
    values of c_R and gamma are inputs (not computed in the paper).
    Evaluated by composite Gauss-Legendre quadrature on [0, k_max], k_max = sqrt(20 /
    (gamma t)) (integrand < e^-40); ``r`` array, scalar ``t``.
    """
    r = np.atleast_1d(np.asarray(r, dtype=float))
    kmax = np.sqrt(20.0 / (gamma * t))
    if n_k is None:
        n_k = int(200 + 2.0 * kmax * (r.max() + 2 * c_R * t))
    k, wk = gauss_legendre(0.0, kmax, n_k)
    wk = wk * k * np.cos(c_R * k * t) ** 2 * np.exp(-2 * gamma * k**2 * t)
    return A0**2 / (2 * np.pi) * (j0(np.outer(r, k)) @ wk)


def B_tensorial_3d(r, t, c_R, gamma, A0=1.0, n_k=None):
    """``B(r,t) = C(0,t) - C(r,t)`` in 3D (figure ``corr3D``); see
    :func:`C_tensorial_3d` for the reading.  ``C(0,t)`` in closed form:
    ``A0^2/(16 pi gamma t) [2 - 2 u D(u)]``, ``u = c_R sqrt(t/(2 gamma))``,
    D = Dawson's integral.  Peak of C (dip of B) near ``r = 2 c_R t``.
    """
    u = c_R * np.sqrt(t / (2 * gamma))
    C0 = A0**2 / (16 * np.pi * gamma * t) * (2 - 2 * u * dawsn(u))
    return C0 - C_tensorial_3d(r, t, c_R, gamma, A0, n_k)
