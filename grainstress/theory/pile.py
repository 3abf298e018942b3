"""Sandpile with a biased scalar model (Edwards' arches), eqs. ``epe``/``eps``.

    d_t w + d_x [V0 sign(x) w] = rho0 + D0 d_xx w ,   |x| <= c t,

``t`` = depth below the apex, ``c = 1/tan(phi)`` (phi: slope angle of the
pile), so the pile occupies ``|x| <= c t`` at depth t; ``0 < V0 < c``.
Units: any consistent length unit for x and t (lengths and depths in the
same unit), ``D0`` in length, ``rho0`` weight per area; ``w`` is weight per
length.
"""
from __future__ import annotations

from collections import namedtuple

import numpy as np
from scipy.linalg import solve_banded

__all__ = ["pile_profile_eps", "center_weight_large_t", "solve_epe",
           "EpeSolution", "epe_center_weight"]


def pile_profile_eps(x, t, V0, c, rho0=1.0):
    """Eq. ``eps``: the D0 = 0 solution of eq. ``epe`` (symmetric in x).

    ``w = rho0 |x| / V0`` for ``|x| <= V0 t``;
    ``w = rho0 (c t - |x|) / (c - V0)`` for ``V0 t <= |x| <= c t``; 0 outside
    the pile.  The total weight ``int w dx = rho0 c t^2`` (the pile above).
    ``x``, ``t`` broadcast.

    >>> pile_profile_eps([0.0, 0.2, 0.4, 0.7, 1.0], 1.0, 0.4, 1.0).round(6).tolist()
    [0.0, 0.5, 1.0, 0.5, 0.0]
    """
    if not 0.0 < V0 < c:
        raise ValueError("need 0 < V0 < c")
    ax = np.abs(np.asarray(x, dtype=float))
    t = np.asarray(t, dtype=float)
    inner = rho0 * ax / V0
    outer = rho0 * (c * t - ax) / (c - V0)
    return np.where(ax <= V0 * t, inner, np.where(ax <= c * t, outer, 0.0))


def center_weight_large_t(V0, D0, rho0=1.0):
    """Large-t limit of ``w(0, t)`` for eq. ``epe``: ``rho0 D0 / V0^2``.

    Derived here (not printed in the paper, which states the scaling
    ``w(0,t) ~ D0/V0^2``, t-independent, figure ``pep``): ``w(0,t) = rho0
    int_0^t n(0,s) ds`` where ``n`` evolves a uniform unit density under the
    drift ``V0 sign(x)``; its Laplace transform at E -> 0 gives exactly
    ``D0 / V0^2`` (free-surface effects neglected, valid for
    ``t >> D0/V0^2`` and ``c t >> D0/V0``; convergence ~ exp(-V0^2 t/4D0)).
    """
    return rho0 * D0 / V0**2


EpeSolution = namedtuple("EpeSolution", "t s x w")
EpeSolution.__doc__ = """Output of :func:`solve_epe` (half pile x >= 0).

t: (n_t,) output depths; s: (n,) cell centres in s = x/(c t) in (0, 1);
x: (n_t, n) = c t s; w: (n_t, n) weight per length at those points."""


def _sg_coeffs(u, Dn, h):
    """Scharfetter-Gummel face flux ``F = A W_left - B W_right`` for
    ``F = u W - Dn dW/ds``; exact for steady 1-D advection-diffusion,
    reduces to upwind when Dn = 0 and to central differences when u = 0."""
    u = np.asarray(u, dtype=float)
    if Dn == 0.0:
        return np.maximum(u, 0.0), np.maximum(-u, 0.0)
    P = u * h / Dn
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        bern = lambda z: np.where(np.abs(z) < 1e-10, 1.0 - z / 2, z / np.expm1(z))
        return Dn / h * bern(-P), Dn / h * bern(P)


def solve_epe(t_out, V0, D0, c=1.0, rho0=1.0, n_cells=2000, t_start=None,
              rel_dt=5e-3, dt_max_frac=1.0, surface="noflux"):
    """Finite-volume solver of eq. ``epe`` inside the growing pile.

    Method: by symmetry only ``x >= 0`` is solved, in the similarity
    coordinate ``s = x/(c t) in [0, 1]`` (fixed grid of ``n_cells`` cells of
    width h).  With ``W(s,t) = w(x,t)`` the exact conservative form is
    ``d_t (c t W) = rho0 c t - d_s Phi``, ``Phi = (V0 - c s) W - (D0/(c t)) d_s W``
    (the ``- c s W`` term is the flux through the moving cell faces).  Face
    fluxes are Scharfetter-Gummel (second order when the diffusion is
    resolved, upwind when not, exact D0 = 0 limit); time stepping is
    variable-step BDF2 (second order, L-stable; first step implicit Euler)
    for ``m = t W`` with ``dt = min(rel_dt t, dt_max_frac tau)``, where
    ``tau = D0 / max(V0, c - V0)^2`` is the relaxation time of the stationary
    layers at the axis and at the surface.  BDF2 is exact for the quadratic
    growth of the total weight, which is therefore conserved to rounding.

    Boundary conditions (a reading; the paper gives none):
      * ``s = 0`` (pile axis): zero flux, by the symmetry w(-x) = w(x).
      * ``s = 1`` (free surface), ``surface="noflux"`` (default): no weight
        crosses the surface, ``Phi = 0``; then ``int w dx = rho0 c t^2``
        exactly (vertical force balance of the pile above depth t).
        ``surface="dirichlet"``: ``w = 0`` on the surface (stress-free),
        which lets a little weight diffuse out.  Both tend to eq. ``eps`` as
        D0 -> 0 (the surface is an inflow boundary of the s-frame advection,
        ``V0 - c < 0``).
    Initial condition: eq. ``eps`` at ``t_start`` (default ``1e-3 max(t_out)``);
    its influence decays as the pile grows.

    Returns :class:`EpeSolution` (half pile).  Resolution: the axis layer has
    width ``D0/V0``, which must exceed a few ``c t / n_cells``.
    """
    t_out = np.atleast_1d(np.asarray(t_out, dtype=float))
    if not 0.0 < V0 < c:
        raise ValueError("need 0 < V0 < c")
    n = int(n_cells)
    h = 1.0 / n
    s = (np.arange(n) + 0.5) * h
    sf = np.arange(1, n) * h                       # interior faces
    uf = V0 - c * sf
    t = float(t_start) if t_start is not None else 1e-3 * t_out.max()
    tau = D0 / max(V0, c - V0) ** 2      # fastest stationary layer time
    dt_max = dt_max_frac * tau if D0 > 0 else np.inf
    W = pile_profile_eps(c * t * s, t, V0, c, rho0)
    m_prev, dt_prev = None, None           # for BDF2: m = t W
    res = np.empty((t_out.size, n))
    order = np.argsort(t_out)
    k = 0
    while k < t_out.size and t_out[order[k]] <= t:
        res[order[k]] = W
        k += 1
    r_base = 1.0 / (c * h)
    while k < t_out.size:
        t1 = min(t + min(rel_dt * t, dt_max), t_out[order[k]])
        dt = t1 - t
        A, B = _sg_coeffs(uf, D0 / (c * t1), h)
        Aw = np.zeros(n + 1)                       # faces 0..n (s = 0 .. 1)
        Bw = np.zeros(n + 1)
        Aw[1:n], Bw[1:n] = A, B
        if surface == "dirichlet":
            Ad, _ = _sg_coeffs(np.array([V0 - c]), D0 / (c * t1), h / 2)
            Aw[n] = Ad[0]
        elif surface != "noflux":
            raise ValueError("surface must be 'noflux' or 'dirichlet'")
        m = t * W
        if m_prev is None:                 # implicit Euler, exact source
            g, rhs = dt, m + rho0 * (t1**2 - t**2) / 2.0
        else:                              # variable-step BDF2
            om = dt / dt_prev
            g = dt * (1 + om) / (1 + 2 * om)
            rhs = ((1 + om) ** 2 * m - om**2 * m_prev) / (1 + 2 * om) \
                + g * rho0 * t1
        r = g * r_base
        ab = np.zeros((3, n))
        ab[1] = t1 + r * (Aw[1:] + Bw[:-1])
        ab[0, 1:] = -r * Bw[1:n]
        ab[2, :-1] = -r * Aw[1:n]
        W = solve_banded((1, 1), ab, rhs)
        m_prev, dt_prev = m, dt
        t = t1
        while k < t_out.size and t_out[order[k]] <= t * (1 + 1e-12):
            res[order[k]] = W
            k += 1
    return EpeSolution(t_out, s, c * t_out[:, None] * s[None, :], res)


def epe_center_weight(sol):
    """``w(0, t)`` from an :class:`EpeSolution`, shape ``(n_t,)``.

    w is even but has a kink on the axis: zero flux there means
    ``V0 w(0) = D0 d_x w(0+)``.  Hence the one-sided linear extrapolation
    ``(3 W_0 - W_1)/2`` from the first two cells (error O(dx^2))."""
    return (3.0 * sol.w[:, 0] - sol.w[:, 1]) / 2.0
