"""The characteristics network of section ``numerics`` (figures ``reseau``, ``carac``), written once.

Geometry.  Generation n holds W points (periodic silo, spacing a = 1).  Point
i sits at x = i + n/2 + ξ and depth t = n·τ0 + η, τ0 = a/(2c0): (i + n/2, nτ0)
is where it would be without disorder, so ξ and η stay small (good for
float32) and the periodic wrap needs no special case.  Child i of generation
n+1 is born from its left parent i (x', t', speed c') and right parent i+1
(x'', t'', c''), at the crossing of the right-going characteristic of the
left parent (dx/dt = +c') with the left-going one of the right parent
(dx/dt = -c'')::

    s = t - t' = (Δx + c''·Δt)/(c' + c''),   Δx = x'' - x' = 1 + ξ'' - ξ',  Δt = t'' - t' = η'' - η'
    x = x' + c'·s

Local arching (figure ``reseau`` (b)).  The cones do not intersect when the
crossing lies before the later parent, s < max(Δt, 0): the later parent sits
inside the earlier one's forward cone.  The child then coincides with the
*later* parent ((x'', t'') in the figure, where the left cone is the wide
one; the mirror case is its mirror image, so that the rule keeps the x -> -x
symmetry and time never runs backwards: t_child >= max(t', t'') always).
A child lies between its parents, x' <= x <= x'' (clamped, so that rounding
of the crossing never breaks it): the order of the points, hence the network,
is preserved (to one rounding of ξ ± ½ where two children share a parent).

Forces (eqs. ``equiF1``/``equiF2`` with σxx = c²σzz along each line).  A point
holds (F_x, F_t) and sends it along its two outgoing characteristics (±c, 1):
F = T_R·(c, 1) + T_L·(-c, 1), i.e. T_R = (F_t + F_x/c)/2 to child i (right-
going) and T_L = (F_t - F_x/c)/2 to child i-1 (left-going).  Written as an
emission whose second leg takes the remainder (as :mod:`.tensorial` does)::

    T_R = ½(F_t + F_x/c),  X_R = c·T_R,   T_L = F_t - T_R,  X_L = F_x - X_R

so that a parent emits what it holds to one rounding, both components.  A
child sums, in this order, body + (X_R, T_R) of its left parent + (X_L, T_L)
of its right parent (:func:`tensorial.child` order).

Restart onto the regular lattice (the first bare-diffusion scheme of section
``numerics``).  Every old point deposits its force on its two nearest
regular sites (cloud in cell): with ξ = d + f, d = floor(ξ), f ∈ [0, 1), it
sends (1 - f)·F to site i + d and f·F to site i + d + 1 (the right part
f·F, the left part the remainder).  Sites are the undisordered positions of
the same generation, so the new points have ξ = η = 0.

Other readings of the restart (scene key ``model.restart``, issue 17; the
default above is ``"cic"``):

* ``"cic_staggered"``: the m-th restart (m = 1, 2, ...) lays the new points at
  ξ = φ_m = (m mod 2)/2 (:func:`staggered_phase`), i.e. on the regular
  lattice shifted by a/2 from the previous restart's, and deposits by cloud in
  cell relative to those sites, r = ξ - φ_m (:func:`site_offset`): each old
  point sits about half-way between two new sites and gives each about half;
* ``"nearest_conservative"``: the whole force to the nearest site,
  d = floor(ξ + ½) (:func:`nearest_cell`, ties to the right);
* ``"nearest"``: new site j takes the mean of the nearest old point on each
  side, :func:`nearest_mean`, or the value of an old point exactly at j;
  positions relative to the site are r = (i - j) + ξ_i (unwrapped index i,
  :func:`relative_position`), the nearest on the left the largest r < 0, on
  the right the smallest r > 0 (the first met in increasing i on ties); not
  conservative.

``restart_shear = "reset"`` lays the new points with F_x = 0;
``restart_at = "depth"`` re-lays a realisation's generation n when its mean
depth n·τ0 + mean(η) (:func:`mean_depth`, a sequential float64 sum) reaches
(k + 1)·t_D after k restarts (:func:`depth_due`), and the new points keep
that mean depth: η = mean(η).

Speeds (section ``numerics``): θ uniform in ±Δπ/4, c0(x,t) = c0·tan(π/4 + θ).

Sandpile (eq. ``eps``, :mod:`.pile`).  A point of generation n at (x, t)
holds a grain if |x - x_c| <= c_n·(t/τ0 + cap), c_n = τ0/tan φ the pile's edge
speed in columns per generation: :func:`pile.inside_pile` with the depth in
generations, t/τ0 = n + η/τ0 (:func:`generation_depth`), and x relative to
the axis wrapped into [-W/2, W/2) (:func:`observe.centred_x`); in float64.

Free names: ``real``, ``tan``, ``floor``, ``floor_int``, ``select``,
``minimum``, ``maximum``.
"""

QUARTER_PI = 0.7853981633974483


def speed(u, c0, delta):
    """c = c0·tan(π/4 + θ), θ = Δ(π/4)(2u - 1) uniform in ±Δπ/4 (u uniform on (0, 1))."""
    return c0 * tan(real(QUARTER_PI) * (real(1.0) + delta * (real(2.0) * u - real(1.0))))


def emit_t_right(ft, fx, c):
    """T_R = ½(F_t + F_x/c): vertical component sent along (c, 1) to the child on the right-going line."""
    return real(0.5) * (ft + fx / c)


def emit_x_right(c, tr):
    """X_R = c·T_R: the horizontal component that travels with T_R."""
    return c * tr


def emit_rest(f, right):
    """The left-going leg takes the remainder: T_L = F_t - T_R, X_L = F_x - X_R."""
    return f - right


def gather(body, from_left, from_right):
    """A child's component: body + (right-going leg of its left parent) + (left-going leg of its right parent)."""
    return body + from_left + from_right


def crossing(xi_l, xi_r, eta_l, eta_r, c_l, c_r):
    """s = t - t' of the crossing of the left parent's right-going line with the right parent's left-going one."""
    return (real(1.0) + (xi_r - xi_l) + c_r * (eta_r - eta_l)) / (c_l + c_r)


def arches(s, eta_l, eta_r):
    """True where the cones do not intersect: the crossing lies before the later parent (figure ``reseau`` (b))."""
    return s < maximum(eta_r - eta_l, real(0.0))


def child_xi(xi_l, xi_r, eta_l, eta_r, c_l, s, arch):
    """ξ of the child (x - (i + (n+1)/2)): the crossing, or the later parent when the cones do not meet.

    Clamped into [ξ' - ½, ξ'' + ½] (x' <= x <= x''), so that the points stay ordered whatever the rounding.
    """
    lo = xi_l - real(0.5)
    hi = xi_r + real(0.5)
    cross = minimum(maximum(lo + c_l * s, lo), hi)
    later = select(eta_r >= eta_l, hi, lo)
    return select(arch, later, cross)


def child_eta(eta_l, eta_r, s, tau0, arch):
    """η of the child (t - (n+1)τ0): the crossing, or the later parent's depth when the cones do not meet."""
    later = maximum(eta_l, eta_r)
    return select(arch, later, eta_l + s) - tau0


def generation_depth(n, eta, tau0):
    """t/τ0 = n + η/τ0: the depth of a point of generation n in generations (the pile's row coordinate)."""
    return real(n) + eta / tau0


def cell_offset(xi):
    """d = floor(ξ): the point deposits on sites i + d and i + d + 1 at a restart."""
    return floor_int(xi)


def cell_fraction(xi, d):
    """f = ξ - d ∈ [0, 1): the share deposited on the right-hand site (exact in floating point)."""
    return xi - real(d)


def deposit_right(f, value):
    """f·F: the part deposited on site i + d + 1."""
    return f * value


def staggered_phase(m):
    """φ_m = (m mod 2)/2: ξ of the points laid by the m-th restart of the ``cic_staggered`` reading."""
    return real(0.5) * real(m % 2)


def site_offset(xi, phase):
    """r = ξ - φ: the offset of a point from its site of the re-laid lattice (at ξ = φ)."""
    return xi - phase


def nearest_cell(r):
    """d = floor(r + ½): the nearest site i + d of a point at offset r (``nearest_conservative``)."""
    return floor_int(r + real(0.5))


def relative_position(offset, xi):
    """r = (i - j) + ξ_i: x of old point i (unwrapped index) relative to new site j, in a."""
    return real(offset) + xi


def nearest_mean(left, right):
    """The ``nearest`` reading's new value: the plain mean of the nearest old point on each side."""
    return real(0.5) * (left + right)


def mean_depth(n, eta_sum, width, tau0):
    """n·τ0 + Σ η/W: the mean depth of a generation's points (float64; Σ η summed in increasing i)."""
    return real(n) * tau0 + eta_sum / real(width)


def depth_due(depth, k, t_d):
    """A realisation with k restarts behind it restarts once its generation's mean depth reaches (k + 1)·t_D."""
    return depth >= real(k + 1) * t_d


def wrap(k, width):
    """k modulo width in [0, width) for either sign convention of %."""
    return ((k % width) + width) % width


def hist_bin_finite(u, u_max, bins_per_unit, bins):
    """Bin of u = F_t/<F_t> on [0, u_max) as ``observe.hist_bin``, with NaN and +inf in the over-flow bin.

    -1 below 0, ``bins`` at or above u_max: for large Δ the forces grow exponentially and may overflow,
    and a NaN must still land in a valid bin.
    """
    s = select(u < u_max, u, u_max)
    b = floor_int(s * bins_per_unit)
    return select(u < real(0.0), -1, minimum(b, bins))


def nearest_column(i, half, xi, width):
    """Response bin of point i: the column j whose centre j + h_n is nearest to x (h_n = (n mod 2)/2).

    ``half`` = ⌊n/2⌋ (mod width): x - h_n = i + ⌊n/2⌋ + ξ, rounded half up.
    """
    return wrap(i + half + floor_int(xi + real(0.5)), width)
