"""Section 2.5 geometry and texture of the q-model, written once: the sandpile, Edwards' bias, walls.

Sandpile (eq. ``eps``).  Column i of row t sits at x = i + s_t - x_c columns from
the pile axis x_c (s_t = :func:`lattice.row_shift`); the grain exists, and has
weight w_g, only inside the pile, |x| <= c·(t + cap) (+1e-9, so that a site exactly
on the edge counts as inside whatever the rounding of c), with c the edge speed in
columns per row.  The geometry is evaluated in float64 on every precision.

Edwards' biased model (eq. ``epe``, N = 2): v = V0·sign(x) (+ noise·(2u - 1)), and
q_0 = (1 - v)/2, the other leg taking the remainder; in the state precision.

Reflecting walls: the amounts of leg k of the parents whose child would lie
beyond a side are summed (in increasing parent column) and added to the edge
child, after that child's in-lattice leg k (``reflected``).

Free names: ``real``, ``select``, ``absolute``.
"""


def pile_x(i, shift, centre):
    """x = i + s_t - x_c: the column's distance from the pile (and bias) axis, in columns (float64)."""
    return real(i) + shift - centre


def parent_shift(child_shift):
    """s_t from s_{t+1} on the staggered N = 2 lattice (figure ``liufig``): s_t + s_{t+1} = 1/2."""
    return real(0.5) - child_shift


def inside_pile(x, c, t, cap):
    """|x| <= c·(t + cap) + 1e-9: the site of row t at x holds a grain (eq. ``eps``)."""
    return absolute(x) <= c * real(t + cap) + real(1e-9)


def pile_body(inside, wg):
    """The grain weight of a site: w_g inside the pile, 0 outside."""
    return select(inside, wg, real(0.0))


def sign(x):
    """sign(x) as a real: -1, 0 or +1."""
    return select(x > real(0.0), real(1.0), select(x < real(0.0), real(-1.0), real(0.0)))


def bias_drift(v0, sgn):
    """<v> = V0·sign(x): the mean drift of Edwards' model (eq. ``epe``)."""
    return v0 * sgn


def bias_noisy(v, noise, u):
    """v + noise·(2u - 1): the drift plus the usual disorder (u uniform on (0, 1))."""
    return v + noise * (real(2.0) * u - real(1.0))


def bias_fraction(v):
    """q_0 = (1 - v)/2 (q_1 = 1 - q_0 is the remainder leg)."""
    return real(0.5) * (real(1.0) - v)


def reflected(acc, lost):
    """An edge child after a reflecting wall returned ``lost`` (the leg's summed outgoing amounts)."""
    return acc + lost
