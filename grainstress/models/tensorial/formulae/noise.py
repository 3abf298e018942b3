"""Random coefficients of the tensorial models, from uniforms u ∈ (0, 1).

A random coefficient is ``c = mean + scale·v`` with a noise v of one of three
laws (``scale`` = mean gives the relative form c = mean·(1 + v) of eq. ``CRR``):

* ``uniform``:  v = σ·√3·(2u - 1), zero mean, standard deviation σ, |v| ≤ σ√3;
* ``gaussian``: v = σ·z, z standard normal by Box–Muller from two uniforms,
  clipped to |z| ≤ z_max (a truncation the stability check can bound);
* ``angle``:    the paper's recipe (section ``numerics``): θ uniform in
  [-Δπ/4, Δπ/4] and c0(x,t) = c0·tan(π/4 + θ), i.e. for η = c0²(1 + v),
  1 + v = tan²(π/4 + θ) and v = 4 tanθ/(1 - tanθ)².  Here σ is Δ; v has a
  positive mean of order Δ² (the footnote after eq. ``ctes2``);
* ``band``:     a band-limited field across the row, v(x) = σ√(2/M) Σ_{n=1..M} cos 2π(n x/W + u_n)
  with M uniform phases per block of rows: its spectrum is flat on the M wavenumbers
  2πn/W (cutoff Λ = 2πM/W), zero elsewhere, so it is smooth over W/M columns; variance σ²,
  |v| ≤ σ√(2M).  It is the noise for which eq. ``coeff1``'s H(q, τ) ≈ τ can hold (c0Λℓ_t ≪ 1).
  Antithetic pairs (:func:`antithetic_phase`): the second member shifts every phase by 1/2 (v -> -v).

The three-leg model draws its middle-leg fraction p = p_M·u (fig. ``threeleg``).

Free names: ``real``, ``log``, ``sqrt``, ``cos``, ``tan``, ``minimum``,
``maximum``, ``select``.
"""

TWO_PI = 6.283185307179586
QUARTER_PI = 0.7853981633974483
SQRT3 = 1.7320508075688772


def box_muller(u1, u2):
    """One standard normal from two uniforms: z = √(-2 ln u1)·cos(2π u2) (u1 is never 0)."""
    return sqrt(real(-2.0) * log(u1)) * cos(real(TWO_PI) * u2)


def clip(z, zmax):
    """z clipped to [-zmax, zmax] (branch-free)."""
    return minimum(maximum(z, -zmax), zmax)


def noise_uniform(u, sigma):
    """v = σ√3(2u - 1): zero mean, variance σ²."""
    return sigma * real(SQRT3) * (real(2.0) * u - real(1.0))


def noise_gaussian(u1, u2, sigma, zmax):
    """v = σ·clip(z, z_max), z by Box–Muller."""
    return sigma * clip(box_muller(u1, u2), zmax)


def noise_angle(u, delta):
    """v = tan²(π/4 + θ) - 1 with θ = Δ(π/4)(2u - 1) uniform in ±Δπ/4."""
    c = tan(real(QUARTER_PI) * (real(1.0) + delta * (real(2.0) * u - real(1.0))))
    return c * c - real(1.0)


def band_mode(phase, u):
    """One mode of the band-limited noise, cos 2π(phase + u); ``phase`` = (n x mod W)/W, exact in any precision."""
    return cos(real(TWO_PI) * (phase + u))


def antithetic_phase(u, odd):
    """The phase of member ``odd`` (0 or 1, as a real) of an antithetic pair from the pair's draw u:
    u + odd/2 modulo 1, so that cos 2π(φ + u + 1/2) = -cos 2π(φ + u).  u + 1/2 < 3/2: one subtraction
    is the modulo, exactly (``np.mod`` gives the same bits)."""
    x = u + real(0.5) * odd
    return select(x >= real(1.0), x - real(1.0), x)


def noise_band(mode_sum, sigma, modes):
    """v = σ√(2/M)·Σ_n band_mode: variance σ² for independent uniform phases."""
    return sigma * sqrt(real(2.0) / modes) * mode_sum


def coefficient(mean, scale, v):
    """c = mean + scale·v."""
    return mean + scale * v


def side_sign(i, centre):
    """sign(i - centre) as a real: -1 left of the centre column, 0 on it, +1 right (the FPA texture)."""
    return select(i > centre, real(1.0), select(i < centre, real(-1.0), real(0.0)))


def p_uniform(u, p_max):
    """The three-leg middle-leg fraction p = p_M·u, uniform in [0, p_M]."""
    return p_max * u
