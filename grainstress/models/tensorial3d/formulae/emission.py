"""The conservative emission rule of the 2+1-D tensorial model (one parent grain to its n + 1 children).

A grain at (row t, axial (i, j)) holds (F_t, F_h), F_h = (F_x, F_y) (σzz and (σxz, σyz)).  It has a
vertical leg to the grain right below and n inclined legs to that grain's in-layer neighbours,
at the unit horizontal vectors e_k of :mod:`grainstress.formulae.layer_stars` (n = 4 square,
n = 6 triangular); the lattice has spacing a across and τ down, tan ψ = a/τ, r = τ/a.  Leg k
carries the vertical force f_k and the horizontal force h_k·e_k:

    f_k = (d_t·F_t + 2r·(e_k·F_h))/n
    h_k = tan ψ·f_k                                   (three-leg rule: the force is along the leg)
    h_k = (2 d_h·(e_k·F_h) + 2r·η·F_t)/n              (general rule, ``random_symmetric_3d``)

and the vertical leg takes the remainder, (F_t - Σ_k f_k, F_h - Σ_k h_k e_k), which is
((1 - d_t)F_t, (1 - d_h)F_h) exactly and makes every parent emit what it holds to one rounding.

Moments (Σ_k e_k = 0 and Σ_k e_k e_kᵀ = (n/2)·I for both stars):

* zeroth: the n + 1 legs carry (F_t, F_h) in total: F_t and both components of F_h are conserved;
* first: Σ_k a·e_k f_k = τ·F_h and Σ_k a·e_k ⊗ h_k e_k = τ·η F_t·I, so the continuum limit is
  ∂_t σzz + ∂_x σxz + ∂_y σyz = ρ, ∂_t σiz + ∂_j σij = 0 with σij = η σzz δij: the closure
  σxx = σyy (= η σzz), σxy = 0 of the paper's footnote on the 3D response (footnote ``3D``), and
  ∂_tt σzz = η ∇²σzz, the 2+1-D wave equation with c0² = η.

Three-leg rule (the paper's "legs transport the component parallel to themselves", section
``tensorial``, in 2+1 D): leg k points along (a·e_k, τ), so its force is (tan ψ·f_k·e_k, f_k); a
fraction p of F_t goes down the vertical leg (d_t = 1 - p, d_h = 1).  The decomposition of the
parent's force into its legs is then fixed by the closure: on the square star, force balance
(3 equations) and σxx = σyy (1) fix the 4 leg forces; on the triangular star, force balance,
σxx = σyy and σxy = 0 leave one mode, f_k ∝ (-1)^k, which carries no force and no stress and
which a locally symmetric rule excludes (no linear function of (F_t, F_h) has its symmetry).
The general rule at d_h = 1, η = (1 - p)·tan²ψ/2 is the same emission (up to rounding), so

    c0² = (1 - p)·tan²ψ / 2,

half the 2D three-leg's (1 - p)·tan²ψ (eq. after ``equiF2``): the inclined legs share σxx
between two horizontal directions.

Summation order (every backend, so that they agree to rounding): Σ_k f_k and Σ_k h_k e_k in
increasing k; a child sums body + the vertical leg of its own parent + leg k of the parent at
(i - di_k, j - dj_k), in increasing k.  A vector component that is zero for leg k (the square
star's e_k) is left out of every sum (it would add ±0).

Free names: ``real``.
"""


def along(ex, fx, ey, fy):
    """e_k·F_h for a leg with two non-zero components."""
    return ex * fx + ey * fy


def along_axis(e, f):
    """e_k·F_h for a leg along one axis (the other component of e_k is zero)."""
    return e * f


def leg_vertical(inv_n, dt, ft, two_r, eh):
    """f_k = (d_t·F_t + 2r·(e_k·F_h))/n, with ``inv_n`` = 1/n and ``two_r`` = 2τ/a."""
    return inv_n * (dt * ft + two_r * eh)


def leg_parallel(tan_psi, fk):
    """h_k = tan ψ·f_k: the three-leg rule, the leg's force along the leg."""
    return tan_psi * fk


def leg_horizontal(inv_n, two_dh, eh, two_r_eta, ft):
    """h_k = (2 d_h·(e_k·F_h) + 2r·η·F_t)/n: the general rule (``two_dh`` = 2 d_h, ``two_r_eta`` = 2rη)."""
    return inv_n * (two_dh * eh + two_r_eta * ft)


def rest(f, legs):
    """The vertical leg's share of a component: F - (what the inclined legs carry)."""
    return f - legs


def three_leg_spread(p):
    """d_t = 1 - p: the fraction of F_t sent down the inclined legs (fig. ``threeleg``)."""
    return real(1.0) - p


def p_uniform(u, p_max):
    """The middle-leg fraction p = p_M·u, uniform in [0, p_M], one per grain."""
    return p_max * u


def eta_uniform(u, c0sq, amp):
    """η = c0²·(1 + v), v = σ√3·(2u - 1) (``amp`` = σ√3): the random symmetric closure σxx = σyy = η σzz
    (eq. ``CRR`` in 2+1 D), one per grain."""
    return c0sq * (real(1.0) + amp * (real(2.0) * u - real(1.0)))


def two_r_times(two_r, eta):
    """2r·η, the coefficient of F_t in h_k, for a grain's own η."""
    return two_r * eta
