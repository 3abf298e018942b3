"""The conservative emission rule of the tensorial models (design note "lattice schemes").

Every parent grain at (row t, column i) holds (F_t, F_x) and sends to its
three children at columns i + δ, δ ∈ {-1, 0, +1}, of row t + 1, for each
component c ∈ {t, x}:

    T_c(±1) = ½·(d_c·F_c ± (τ/a)·flux_c)
    T_c(0)  = F_c - (T_c(+1) + T_c(-1))        (= (1 - d_c)·F_c exactly)
    flux_t  = η'·F_x + μ'·F_t
    flux_x  = η·F_t  + μ·F_x

with the parent's own coefficients.  Zeroth moment: Σ_δ T_c = F_c (the
middle leg takes the remainder, so a parent emits what it holds to one
rounding, as :mod:`qsplit` does for the q-model).  First moment:
Σ_δ δ·a·T_c = τ·flux_c, so the continuum limit is eqs. ``equiF1bis`` and
``equiF2bis``.  The three-leg model (eqs. ``wemicro1``, ``wemicro2``) is the
case d_t = 1 - p, d_x = 1, η' = 1, η = (1 - p)·tan²ψ, μ = μ' = 0.

Summation order of a child j (shared by every backend, so that they agree
bit for bit): ``body + T(+1) of parent j-1 + T(0) of parent j + T(-1) of
parent j+1`` (:func:`child`).

Free names: ``real``.
"""


def scaled_flux(r, a, fa):
    """(τ/a)·(a·F_a): the flux when the second coefficient is absent (zero)."""
    return r * (a * fa)


def scaled_flux2(r, a, fa, b, fb):
    """(τ/a)·(a·F_a + b·F_b): flux_t = η'F_x + μ'F_t, flux_x = ηF_t + μF_x."""
    return r * (a * fa + b * fb)


def emit_plus(d, f, rflux):
    """T(+1) = ½(d·F + (τ/a)·flux): the leg to the right-hand child."""
    return real(0.5) * (d * f + rflux)


def emit_minus(d, f, rflux):
    """T(-1) = ½(d·F - (τ/a)·flux): the leg to the left-hand child."""
    return real(0.5) * (d * f - rflux)


def emit_rest(f, tp, tm):
    """T(0) = F - (T(+1) + T(-1)): the middle leg takes the remainder."""
    return f - (tp + tm)


def child(body, from_left, own, from_right):
    """A child's new value, summed in the fixed order body, T(+1) of j-1, T(0) of j, T(-1) of j+1."""
    return body + from_left + own + from_right


def three_leg_spread(p):
    """d_t = 1 - p: the fraction of F_t that does not go down the middle leg (fig. ``threeleg``)."""
    return real(1.0) - p


def three_leg_eta(p, tan2):
    """η = (1 - p)·tan²ψ = c0² of the three-leg model (after eq. ``equiF2``)."""
    return (real(1.0) - p) * tan2


def characteristic(c0, ft, fx, sign):
    """σ± = c0·F_t ± F_x (``sign`` = ±1): the variables that decouple in the double-scalar model (eq. ``msc1``)."""
    return c0 * ft + sign * fx
