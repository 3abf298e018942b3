"""How a grain splits its weight among its N legs (eq. ``liudiscret`` with N legs).

Per grain and leg k, a family first turns the leg's uniform draw u_k into a
raw leg weight e_k; the fractions are q_k = λ·e_k/Σ_j e_j + (1-λ)/N, with
λ = 1 except for the ``bounded`` family.  The amount sent down leg k is
T_k = q_k·w, except the last leg, which takes the remainder
T_{N-1} = w - Σ_{k<N-1} T_k, so that a grain emits exactly what it holds up
to one rounding (weight conservation holds to rounding on every row, in any
precision).

Free names: ``real``, ``log``, ``exp``, ``floor_int``, ``minimum``, ``select``.
"""


def leg_weight_uniform(u):
    """e = -ln u: exponential leg weights give q flat on the simplex."""
    return -log(u)


def leg_log_weight_power(u, inv_gamma):
    """ln e = (ln u)/γ for e = u^(1/γ), whose q has density ~ q^(γ-1) near 0.

    Kept as a logarithm: for small γ, u^(1/γ) underflows to 0 on every leg of a
    grain at once (float32 below γ ~ 0.05), and Σe = 0 would give q = 0/0.
    """
    return log(u) * inv_gamma


def leg_weight_shifted(log_e, log_e_max):
    """e / e_max = exp(ln e - max_j ln e_j): the power family's weights rescaled by the largest,
    which leaves every q_k = e_k/Σe unchanged and makes Σe >= 1 (no underflow to 0/0)."""
    return exp(log_e - log_e_max)


def spacing(hi, lo):
    """e_k = s_(k+1) - s_(k): the gap between consecutive sorted uniforms.  The N - 1 gaps of N - 1 sorted
    uniforms on [0, 1] and the remainder are flat on the simplex (Dirichlet(1, ..., 1)), the law of the
    normalised exponentials, with one draw fewer and no logarithm (``sampler = "spacings"``)."""
    return hi - lo


def leg_fraction(e, inv_sum, lam, base):
    """q_k = λ·e_k/Σe + (1-λ)/N; ``base`` = (1-λ)/N."""
    return lam * e * inv_sum + base


def uniform2_fraction(u):
    """N = 2, flat q: q_0 = u (one draw instead of two logarithms)."""
    return u


def binary_leg(u, n_legs):
    """The leg that carries all the weight of a ``binary`` grain: floor(u·N) in [0, N-1]."""
    return minimum(floor_int(u * real(n_legs)), n_legs - 1)


def binary_fraction(k, leg):
    """q_k of a binary grain: 1 on its chosen leg, 0 elsewhere."""
    return select(k == leg, real(1.0), real(0.0))


def arches(u, p_arch):
    """True when an ``arching`` grain behaves as ``binary`` (probability p_arch)."""
    return u < p_arch


def leg_amount(q, w):
    """T_k = q_k·w for every leg but the last."""
    return q * w


def last_leg_amount(w, emitted):
    """The last leg takes the remainder, so that Σ_k T_k = w to one rounding."""
    return w - emitted
