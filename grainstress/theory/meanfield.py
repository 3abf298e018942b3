"""Numerical solutions of the mean-field recursion, eq. ``recu`` (section 2).

``P_{j+1}(w) = E_q E_w delta[w - (q_1 w_1 + ... + q_N w_N + w_0)]`` with the
N q's reaching a site independent, each distributed as ``rho(q)`` (they come
from different parents).  As ``j -> inf`` the mean grows like ``j w_0`` and
the normalised weight ``u = w / <w>`` tends to the fixed point of

    u  =law=  q_1 u_1 + ... + q_N u_N ,   E[u] = 1,

which is what the functions below compute (the ``w_0`` term is of relative
order 1/j and drops out).  For ``rho = Beta(g, (N-1) g)`` the exact fixed
point is Gamma(N g, scale 1/(N g)) (``scalar.pstar_pdf``).

q-distributions are passed either as a frozen ``scipy.stats`` distribution
(anything with ``.ppf``; quadrature is then done in probability space, which
copes with integrable singularities of ``rho``) or as a density callable
``rho(q)`` on (0, 1).
"""
from __future__ import annotations

import numpy as np
from scipy.signal import fftconvolve
from scipy.special import logsumexp

from grainstress.theory._quad import gauss_legendre

__all__ = ["q_quadrature", "mean_field_fixed_point", "mean_field_population",
           "mean_field_log_mgf"]


def q_quadrature(q_dist, n=200, lobatto=False):
    """Nodes ``q_m`` and weights ``p_m`` (summing to 1) for ``E_q[f(q)]``.

    ``q_dist``: frozen scipy.stats distribution (uses ``ppf`` at composite
    Gauss-Legendre points of probability space (0,1)) or a density callable on
    (0,1) (Gauss-Legendre in q, weights renormalised).  ``lobatto=True`` uses
    Gauss-Lobatto panels so that the ends of the support (``ppf(0)``,
    ``ppf(1) = q_max``) are nodes.  Returns two arrays of shape ``(m,)``,
    m >= n.
    """
    p, wt = gauss_legendre(0.0, 1.0, n, lobatto=lobatto)
    if hasattr(q_dist, "ppf"):
        q = np.asarray(q_dist.ppf(p), dtype=float)
    else:
        q = p
        with np.errstate(divide="ignore", invalid="ignore"):
            wt = wt * np.nan_to_num(np.asarray(q_dist(q), dtype=float),
                                    posinf=0.0)
    return q, wt / wt.sum()


def _cic(pos, mass, n):
    """Cloud-in-cell deposit of point masses at (fractional) node positions
    onto nodes 0..n-1; conserves mass and first moment; mass beyond the last
    node is dropped."""
    i0 = np.floor(pos).astype(np.int64)
    f = pos - i0
    out = np.bincount(np.clip(i0, 0, n), weights=mass * (1 - f) * (i0 < n),
                      minlength=n + 1)[:n]
    i1 = i0 + 1
    out += np.bincount(np.clip(i1, 0, n), weights=mass * f * (i1 < n),
                       minlength=n + 1)[:n]
    return out


def mean_field_fixed_point(q_dist, N=2, u_max=12.0, n_u=2401, n_q=200,
                           tol=1e-12, max_iter=400, conv="fft"):
    """Stationary normalised solution of eq. ``recu`` on a grid.

    Iterates ``u <- (sum_i q_i u_i) / mean`` on point masses at the nodes
    ``u_j = j du`` (``du = u_max/(n_u-1)``): the product ``q u`` is deposited
    cloud-in-cell (mass and mean conserved), the N-fold sum is an exact
    discrete convolution, and the mean is renormalised to 1 (again CIC).
    Start: all mass at u = 1 (the ordered pile).  Discretisation error of the
    density is O(du^2) (CIC adds variance <= du^2/4 per deposit).

    ``conv="direct"`` uses exact direct convolution (O(n_u^2), all terms
    positive), which keeps the far tail accurate down to ~1e-300 (FFT
    round-off floors it at ~1e-16 of the peak); use it for tail exponents.

    Returns ``(u, p, n_iter)``: node positions ``(n_u,)``, density estimate
    ``(n_u,)`` (node mass / du, first node mass / (du/2)) and iterations used.
    Requires a bounded fixed-point density (e.g. not ``rho ~ q^(g-1)`` with
    ``N g < 1``); use :func:`mean_field_population` otherwise.
    """
    q, pq = q_quadrature(q_dist, n_q)
    du = u_max / (n_u - 1)
    j = np.arange(n_u, dtype=float)
    m = np.zeros(n_u)
    m[int(round(1.0 / du))] = 1.0
    for it in range(1, max_iter + 1):
        y = _cic((q[:, None] * j[None, :]).ravel(),
                 (pq[:, None] * m[None, :]).ravel(), n_u)
        s = y
        for _ in range(N - 1):
            s = (np.convolve(s, y) if conv == "direct"
                 else np.clip(fftconvolve(s, y), 0.0, None))
        k = np.arange(s.size, dtype=float)
        mean = (k * s).sum() / s.sum() * du
        new = _cic(k / mean, s / s.sum(), n_u)
        new /= new.sum()
        delta = np.abs(new - m).max()
        m = new
        if delta < tol:
            break
    p = m / du
    p[0] *= 2.0
    return j * du, p, it


def mean_field_population(sample_q, N=2, n_pop=100_000, n_iter=200, rng=None):
    """Population-dynamics (Monte-Carlo) solution of eq. ``recu``.

    ``sample_q(rng, size) -> array`` draws q's (any law, including atoms such
    as q in {0, 1}).  Each sweep replaces the population by
    ``sum_{i<N} q_i u_{r_i}`` with random members ``r_i`` and renormalises the
    mean to 1.  Returns the ``(n_pop,)`` sample of ``u = w/<w>``.
    """
    rng = np.random.default_rng(rng)
    u = np.ones(n_pop)
    for _ in range(n_iter):
        new = np.zeros(n_pop)
        for _ in range(N):
            new += sample_q(rng, n_pop) * u[rng.integers(0, n_pop, n_pop)]
        u = new / new.mean()
    return u


def mean_field_log_mgf(q_dist, s, N=2, n_q=200, n_iter=400):
    """Log moment-generating function ``log E[exp(s u)]`` of the fixed point.

    Iterates the Laplace-transformed eq. ``recu``,
    ``log M(s) = N log E_q[M(q s)]``, on the increasing grid ``s`` (array,
    > 0, log-spaced recommended), interpolating ``log M`` in ``log s`` and
    using ``log M(s) = s`` (mean 1) below ``s[0]``.  Requires ``E q = 1/N``
    and ``q_max < 1`` (for q_max = 1 the tail is exponential and M diverges
    at finite s).
    The large-s growth ``log M ~ s^kappa`` gives the tail exponent
    ``beta_tail = kappa / (kappa - 1)`` (Kasahara Tauberian theorem).
    The q-quadrature is Gauss-Lobatto in probability space, so that
    ``q_max`` itself is a node: at large s, ``E_q[M(q s)]`` is dominated by
    the top node and a node below ``q_max`` would bias kappa.
    Returns an array shaped like ``s``.
    """
    q, pq = q_quadrature(q_dist, n_q, lobatto=True)
    keep = pq > 0
    q, pq = q[keep], pq[keep]
    s = np.asarray(s, dtype=float)
    ls = np.log(s)
    L = s.copy()                       # start: u = 1 exactly
    lq = np.log(pq)[:, None]
    with np.errstate(divide="ignore"):
        arg = np.log(q)[:, None] + ls[None, :]
    below = arg < ls[0]
    for _ in range(n_iter):
        # log M at q s; log M(s) is convex in s, we interpolate its log
        lL = np.interp(arg, ls, np.log(L))
        Lq = np.where(below, np.exp(arg), np.exp(lL))
        L = N * logsumexp(lq + Lq, axis=0)
    return L
