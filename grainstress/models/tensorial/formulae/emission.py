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

**No-tension rules** (scene key ``model.no_tension``, off by default; issue 17 §4, the
"additional rule ... if the weight becomes locally negative" of section ``numerics``).  A leg
whose vertical force T_t(δ) would be negative (tensile) opens.  Units as above (forces in
grain weights w_g); every function works element-wise on scalars or arrays.

* which leg: :func:`tension_side` s = -1 where T_t(-1) < 0, +1 where T_t(+1) < 0, 0
  where neither (with F_t >= 0 and d_t >= 0 both cannot be, T_t(+1) + T_t(-1) = d_t·F_t;
  the middle leg T_t(0) = (1 - d_t)·F_t never pulls);
* ``open_legs``: the opened leg carries nothing, and the grain's (F_t, F_x) is re-emitted
  through its two remaining legs.  The surviving outer leg (-s) takes the whole first
  moment of F_t, :func:`opened_moment` |T_t(+1) - T_t(-1)| = (τ/a)·|flux_t|, the middle leg
  the rest F_t - |...| (so Σ_δ T_t = F_t and Σ_δ δ·a·T_t = τ·flux_t are both kept: eq.
  ``equiF1bis`` holds grain by grain); the opened leg's horizontal force T_x(s) moves to
  the surviving outer leg (Σ_δ T_x = F_x kept; the x-flux, i.e. the local closure η of
  eq. ``equiF2bis``, changes: σxx is carried by fewer contacts).  In the three-leg model,
  whose legs carry only the force parallel to themselves (fig. ``threeleg``, T_x(δ) =
  δ·tan ψ·T_t(δ)), this is the *unique* compressive re-emission through the two remaining
  legs.  If the first moment exceeds F_t (:func:`outside_cone`: the force (F_x, F_t) points
  outside the lattice cone, |F_x| > tan ψ·F_t in the three-leg model) no compressive
  split over two legs exists, and the grain rests on the surviving outer leg alone, which
  carries (F_t, F_x) whole (a local arch: that contact then carries a tangential force);
* ``arch`` (a local re-arrangement in the spirit of the static avalanches of ref. ``CB``:
  the grain slides off the pulling contact onto its opposite neighbour): whenever a leg
  would pull, the grain rests on the surviving outer leg alone, (F_t, F_x) whole.  F_t and
  F_x are kept; the first moment of F_t is not (the load moves a full column sideways).

Both rules are conservative parent by parent (:func:`kept_t`, :func:`kept_x`,
:func:`reopened`; the middle leg still takes the remainder :func:`emit_rest`), leave a
parent none of whose legs pulls bit for bit unchanged, and make every leg's T_t >= 0, so
that with a top row F_t >= 0 every F_t is >= 0 (a child receives body + legs >= 0).  The
weightless response channel is the *tangent* response (the derivative of the loaded
state with respect to a small load at the source): it takes the loaded channel's
decisions (s, and whether the grain rests on one leg), so it stays linear and conserves
Σg_t, Σg_x, but it may be negative (a response is a difference of loads).

Free names: ``real``, ``select``.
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


def tension_side(tp, tm):
    """s = -1 where the left leg would pull (T_t(-1) < 0), +1 where the right one would (T_t(+1) < 0), else 0."""
    return select(tm < real(0.0), real(-1.0), select(tp < real(0.0), real(1.0), real(0.0)))


def opened_moment(side, tp, tm):
    """s·(T_t(-1) - T_t(+1)): the surviving outer leg's T_t under ``open_legs`` (the first moment of F_t,
    |T_t(+1) - T_t(-1)| where s != 0; multiplying by s = ±1 is exact)."""
    return side * (tm - tp)


def outside_cone(side, tp, tm, f):
    """``open_legs``: whether the first moment exceeds F_t, so the grain must rest on one leg (False where s = 0)."""
    return opened_moment(side, tp, tm) > f


def rests_on_one(side):
    """``arch``: the grain rests on its surviving outer leg alone wherever a leg would pull."""
    return side != real(0.0)


def kept_t(full, f, moment):
    """T_t of the surviving outer leg: the whole F_t (``full``) or the first moment."""
    return select(full, f, moment)


def kept_x(full, fx, xp, xm):
    """T_x of the surviving outer leg: the whole F_x (``full``) or its own plus the opened leg's, T_x(+1) + T_x(-1)."""
    return select(full, fx, xp + xm)


def reopened(side, toward, kept, leg):
    """The leg T(``toward``) (``toward`` = +1 or -1) after the rule: ``kept`` where it is the surviving outer leg
    (s = -toward), 0 where it opened (s = toward), unchanged where no leg pulls (s = 0)."""
    return select(side == -toward, kept, select(side == toward, real(0.0), leg))


def three_leg_spread(p):
    """d_t = 1 - p: the fraction of F_t that does not go down the middle leg (fig. ``threeleg``)."""
    return real(1.0) - p


def three_leg_eta(p, tan2):
    """η = (1 - p)·tan²ψ = c0² of the three-leg model (after eq. ``equiF2``)."""
    return (real(1.0) - p) * tan2


def characteristic(c0, ft, fx, sign):
    """σ± = c0·F_t ± F_x (``sign`` = ±1): the variables that decouple in the double-scalar model (eq. ``msc1``)."""
    return c0 * ft + sign * fx
