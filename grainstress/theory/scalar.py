"""Closed forms of section 2 (the scalar / "Chicago" q-model).

Reference: Claudin, Bouchaud, Cates & Wittmer (1998), "Models of stress
fluctuations in granular media"; equation labels refer to the LaTeX source.

Conventions used in this module
-------------------------------
* ``t`` is depth (the paper's "time"), ``x`` the horizontal coordinate.
* Continuum formulas (``G0``, ``D_R``) use the paper's lattice spacing ``a``
  with the Brillouin-zone cutoff ``Lambda = pi / a`` (noise with
  ``g~_x(q) = 1``, i.e. ``ell_x = a``), and ``sigma`` the rms of the random
  convection ``v``.  Lengths are in units of ``a`` when ``a = 1``.
* Lattice formulas (``lattice_G0``) use **column spacing = 1** and
  **row spacing = 1**.  For N = 2 the paper's ``a`` of eq. ``liudiscret`` is
  the horizontal offset (i -> i +- 1) between a grain and its child, i.e.
  half the column spacing, so ``D0 = a^2 / (2 tau) = 1/8`` column^2/row.
* The letter beta is used twice in the paper: the large-w tail exponent
  (here ``beta_tail``) and the damping coefficient ``beta(k)`` of ``coeff2``
  (see :mod:`grainstress.theory.tensorial`, ``beta_damping``).  Likewise
  alpha names three different things: ``alpha_small_w``, ``alpha_binary_q``
  and the dispersion constant ``alpha_dispersion`` of ``ctes1``.
"""
from __future__ import annotations

import numpy as np
from scipy import stats

__all__ = [
    "pstar_exptail",
    "pstar_pdf",
    "pstar_logpdf",
    "beta_tail",
    "alpha_small_w",
    "alpha_binary_q",
    "G0",
    "D_R",
    "lattice_D0",
    "lattice_G0",
    "lattice_G0_edgeworth",
]


# --------------------------------------------------------------------------
# Stationary weight distribution
# --------------------------------------------------------------------------
def pstar_exptail(w, W):
    """Eq. ``exptail`` literally: ``P*(w) = (w / W^2) exp(-w / W)``.

    ``w`` array (any shape) of weights, ``W > 0`` scalar; mean weight is
    ``2 W = j w_g`` (depth ``j`` rows of grains of weight ``w_g``).  Zero
    for ``w < 0``.  Same shape as ``w``.

    >>> float(pstar_exptail(1.0, 1.0))  # e^-1
    0.36787944117144233
    """
    w = np.asarray(w, dtype=float)
    return np.where(w >= 0, w / W**2 * np.exp(-np.abs(w) / W), 0.0)


def pstar_pdf(u, N=2):
    """Density of the normalised weight ``u = w / <w>`` (eq. ``exptail``).

    The N-leg generalisation quoted after eq. ``exptail``: a Gamma law of
    shape ``N`` and scale ``1/N`` (mean 1, variance ``1/N``),
    ``P*(u) = N^N u^(N-1) exp(-N u) / Gamma(N)``.  For N = 2 this is
    eq. ``exptail`` with ``w = 2 W u``: ``P*(u) = 4 u exp(-2u)``.
    It is the exact stationary solution of the mean-field recursion
    ``recu`` when the q's reaching a site are independent with the marginal
    of the uniform distribution on the simplex, ``Beta(1, N-1)``; more
    generally ``rho = Beta(g, (N-1) g)`` gives shape ``N g`` (pass a
    non-integer ``N`` = ``N g`` for that case).

    ``u``: array (any shape, dimensionless); ``N > 0`` (float allowed).
    Returns an array of the same shape as ``u``.

    >>> round(float(pstar_pdf(0.5, 2)), 12)  # 4 * 0.5 * e^-1
    0.735758882343
    """
    return stats.gamma.pdf(np.asarray(u, dtype=float), N, scale=1.0 / N)


def pstar_logpdf(u, N=2):
    """Natural log of :func:`pstar_pdf` (eq. ``exptail``); ``-inf`` at u<0."""
    return stats.gamma.logpdf(np.asarray(u, dtype=float), N, scale=1.0 / N)


def beta_tail(N, q_max):
    """Large-w tail exponent: ``log P*(w) ~ -w^beta_tail`` (eq. after ``recu``).

    ``beta_tail = log N / log(N q_max)`` when the largest transmission
    coefficient is ``q_max`` (``1/N < q_max <= 1``); 1 for ``q_max = 1``
    and ``+inf`` for ``q_max -> 1/N``.  Not to be confused with the damping
    ``beta(k)`` of eq. ``coeff2``.  Equivalent statement (Laplace transform of
    ``recu``): ``log E[exp(s u)] ~ s^kappa`` with ``kappa = beta/(beta-1) =
    log N / log(1/q_max)``.

    >>> round(beta_tail(2, 0.75), 6)
    1.709511
    """
    N = float(N)
    q_max = np.asarray(q_max, dtype=float)
    if np.any(q_max < 1.0 / N) or np.any(q_max > 1.0):
        raise ValueError("need 1/N <= q_max <= 1")
    with np.errstate(divide="ignore"):
        res = np.log(N) / np.log(N * q_max)
    return float(res) if res.ndim == 0 else res


def alpha_small_w(N, gamma):
    """Small-w exponent ``P*(w) ~ w^(-alpha)`` with ``alpha = 1 - N gamma``.

    For ``rho(q) ~ q^(gamma-1)`` near q = 0 (text after eq. ``exptail``);
    a regular density (gamma = 1) gives ``alpha = 1 - N``, i.e. ``w^(N-1)``.
    """
    return 1.0 - N * np.asarray(gamma, dtype=float)


def alpha_binary_q(N=2):
    """Power-law exponent ``P*(w) ~ w^(-4/3)`` for q in {0, 1} (N = 2).

    Quoted from Coppersmith et al. in section 2; the q in {0,1} model is the
    Scheidegger river network, whose drainage-area exponent in 1+1
    dimensions is 4/3.  Only N = 2 (the paper's statement) is supported.
    """
    if N != 2:
        raise ValueError("the paper quotes alpha = 4/3 only for N = 2")
    return 4.0 / 3.0


# --------------------------------------------------------------------------
# Response function
# --------------------------------------------------------------------------
def G0(x, t, D0):
    """Bare (noiseless) Green function, eq. ``realG0``.

    ``G0(x, t) = theta(t) exp(-x^2 / (4 D0 t)) / sqrt(4 pi D0 t)``, a density
    in x (units 1/length) normalised to 1 for each ``t > 0``; returns 0 for
    ``t <= 0`` (the ``t = 0`` delta function is not represented).
    ``x``, ``t`` broadcast; ``D0 > 0`` in length^2 / depth.

    By eq. ``Q2`` (Ito reading) this is also the *exact average* response
    of the discrete Chicago model; see :func:`lattice_G0`.
    """
    x = np.asarray(x, dtype=float)
    t = np.asarray(t, dtype=float)
    tp = np.where(t > 0, t, 1.0)
    g = np.exp(-(x**2) / (4.0 * D0 * tp)) / np.sqrt(4.0 * np.pi * D0 * tp)
    return np.where(t > 0, g, 0.0)


def D_R(D0, sigma, a=1.0):
    """Renormalised diffusion constant, eq. ``Dchapeau``: ``D0 + sigma^2 Lambda/2``.

    ``Lambda = pi / a``.  Stratonovich reading of the continuum equation
    ``liudiff`` with noise of short but finite correlation depth ``ell_t``;
    the discrete Chicago model is Ito and has ``D = D0`` exactly (eq. ``Q2``),
    so do not compare the lattice model with ``D_R``.
    """
    return D0 + sigma**2 * (np.pi / a) / 2.0


def lattice_D0(N):
    """Bare diffusion constant of the N-leg lattice, (column spacing)^2 / row.

    Leg displacements ``k - (N-1)/2`` (k = 0..N-1) with equal weights 1/N have
    variance ``(N^2 - 1)/12`` per row, so ``D0 = (N^2 - 1)/24``.  N = 2 gives
    1/8, i.e. the paper's ``a^2/(2 tau)`` with ``a`` = half a column.
    """
    return (N * N - 1.0) / 24.0


def _walk_pmf(N, t):
    """pmf of the sum of t iid uniform{0..N-1}: coefficients of
    ((1 + z + ... + z^(N-1)) / N)^t, by binary powering (direct convolution)."""
    base = np.full(N, 1.0 / N)
    out = np.array([1.0])
    p = base
    while t:
        if t & 1:
            out = np.convolve(out, p)
        t >>= 1
        if t:
            p = np.convolve(p, p)
    return out


def lattice_G0(N, t, x_grid):
    """Exact average response of the discrete q-model: the multinomial walk.

    Because each bond appears once on a path (eq. ``Q1``-``Q2``), the average
    of the lattice Green function over independent q's with mean ``1/N``
    equals the fixed-q kernel: an N-leg random walk with leg displacements
    ``k - (N-1)/2`` (units of the column spacing), each with probability 1/N.
    For N = 2 it is the binomial walk with steps +-1/2.

    Parameters: ``N`` >= 2 legs; ``t`` >= 0 integer number of rows;
    ``x_grid`` array of horizontal positions (column units) relative to the
    source.  Reachable sites are ``x = m - t (N-1)/2``, m = 0..t(N-1) (spaced
    by 1; half-integers when ``t (N-1)`` is odd).  Returns the probability
    *mass* at each requested x (0 at unreachable x), same shape as
    ``x_grid``.  Compare with ``G0(x, t, lattice_D0(N))`` (mass = density x
    site spacing 1); the finite-t correction is given by
    :func:`lattice_G0_edgeworth`.

    >>> lattice_G0(2, 2, [-1, -0.5, 0, 1]).tolist()
    [0.25, 0.0, 0.5, 0.25]
    """
    t = int(t)
    if t < 0 or N < 2:
        raise ValueError("need t >= 0 and N >= 2")
    x = np.asarray(x_grid, dtype=float)
    pmf = _walk_pmf(int(N), t)
    m = x + t * (N - 1) / 2.0
    mi = np.rint(m)
    ok = (np.abs(m - mi) < 1e-9) & (mi >= 0) & (mi <= t * (N - 1))
    idx = np.where(ok, mi, 0).astype(np.int64)
    return np.where(ok, pmf[idx], 0.0)


def lattice_G0_edgeworth(N, t, x):
    """``G0`` plus the first finite-t (Edgeworth) correction of ``lattice_G0``.

    For a symmetric lattice walk with step variance ``s2 = (N^2-1)/12`` and
    step excess kurtosis ``kappa = -6 (N^2+1) / (5 (N^2-1))`` (-2 for N=2),
    the local limit theorem gives, at reachable sites,
    ``pmf(x) = G0(x) [1 + kappa He4(z) / (24 t)] + O(t^-5/2)``,
    ``z = x / sqrt(s2 t)``, ``He4(z) = z^4 - 6 z^2 + 3``; without the bracket
    the error is ``O(t^-3/2)`` (e.g. ``pmf(0) = G0(0) (1 - 1/(4t))`` for N=2,
    even t).  Units: column spacing 1, rows 1.  Shape of ``x``.
    """
    s2 = (N * N - 1.0) / 12.0
    kappa = -6.0 * (N * N + 1.0) / (5.0 * (N * N - 1.0))
    x = np.asarray(x, dtype=float)
    z2 = x**2 / (s2 * t)
    he4 = z2**2 - 6.0 * z2 + 3.0
    return G0(x, t, s2 / 2.0) * (1.0 + kappa * he4 / (24.0 * t))
