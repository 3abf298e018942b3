"""Stress histograms of the double-scalar model (section 5.1, eqs. ``his1``-``his4``).

With ``mu = mu' = c0 v1``, ``eta' = eta/c0^2 = 1 + v2`` the fields
``sigma_+- = c0 F_t +- F_x`` obey two independent scalar models (eqs.
``msc1``, ``msc2``), so with c0 = 1, ``sigma_zz = (w1 + w2)/2`` and
``sigma_xz = (w1 - w2)/2`` (eqs. ``his1``, ``his2``), w1, w2 iid ~ P*.

Normalisation reading.  Eqs. ``his3``/``his4`` (N = 2) are reproduced by
  (a) ``sigma = (w1 +- w2)/2`` with P* of eq. ``exptail`` at ``W = 1``, i.e.
      ``<w> = 2W = 2``; equivalently
  (b) ``sigma = w1 +- w2`` with ``<w> = 1`` (as noted in
      design/lattice-schemes.md).
They are the same statement; the functions below implement eqs. ``his1``/
``his2`` literally with a parameter ``mean_w`` (default 2, so that the N = 2
defaults are eqs. ``his3``/``his4`` exactly; ``<sigma_zz> = mean_w``).  To
compare shapes with simulations, normalise by the mean at that depth.
"""
from __future__ import annotations

import numpy as np
from scipy import special, stats

__all__ = ["P_szz", "P_sxz", "his3", "his4"]


def P_szz(s, N=2, mean_w=2.0):
    """Eq. ``his1``: density of ``sigma_zz = (w1 + w2)/2``, w_i ~ Gamma(N, mean mean_w).

    A Gamma law of shape ``2N`` and scale ``mean_w / (2N)`` (the text: "a
    Gamma distribution of parameter 2N", relative variance halved to
    1/(2N)).  ``s`` array, returns same shape.
    """
    return stats.gamma.pdf(np.asarray(s, float), 2 * N, scale=mean_w / (2.0 * N))


def P_sxz(s, N=2, mean_w=2.0):
    """Eq. ``his2``: density of ``sigma_xz = (w1 - w2)/2``, w_i ~ Gamma(N, mean mean_w).

    ``d = w1 - w2`` is variance-gamma: with ``theta = mean_w / N``, ``nu = N - 1/2``,
    ``f_d(d) = |d|^nu K_nu(|d|/theta) / (theta^{N+1/2} sqrt(pi) Gamma(N) 2^nu)``,
    ``f_d(0) = Gamma(N - 1/2) / (2 theta sqrt(pi) Gamma(N))``; returns
    ``2 f_d(2 s)``.  Even in s; same shape as ``s``.
    """
    d = 2.0 * np.abs(np.asarray(s, float))
    th = mean_w / N
    nu = N - 0.5
    dz = np.where(d > 0, d, 1.0)
    with np.errstate(under="ignore"):
        f = dz**nu * special.kv(nu, dz / th) / (
            th ** (N + 0.5) * np.sqrt(np.pi) * special.gamma(N) * 2**nu)
    f0 = special.gamma(N - 0.5) / (2 * th * np.sqrt(np.pi) * special.gamma(N))
    return 2.0 * np.where(d > 0, np.nan_to_num(f), f0)


def his3(s):
    """Eq. ``his3`` as printed: ``(8/3) s^3 e^{-2 s}`` for s >= 0 (N = 2)."""
    s = np.asarray(s, float)
    return np.where(s >= 0, 8.0 / 3.0 * s**3 * np.exp(-2.0 * np.abs(s)), 0.0)


def his4(s):
    """Eq. ``his4`` as printed: ``(|s| + 1/2) e^{-2|s|}`` (N = 2)."""
    s = np.abs(np.asarray(s, float))
    return (s + 0.5) * np.exp(-2.0 * s)
