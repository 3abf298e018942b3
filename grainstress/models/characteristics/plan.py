"""The characteristics network (section ``numerics``) as one kernel plan.

State per realisation and point i of the current generation n (shapes
(batch, width) on NumPy, (width, batch) on Warp): the offsets (ξ, η) of the
point from its undisordered place (i + n/2, n·τ0), τ0 = a/(2c0), the force
(F_x, F_t) of the loaded channel (grain weight w_g added to F_t of every
child) and, when a response is observed, (g_x, g_t) of the weightless
response channel (a unit vertical force on point ``response_source`` of
generation 0), which shares the network and the speeds.

Generation ↔ depth: depth d (the ``depth`` coordinate of every output) is
generation n = d - 1; its nominal physical depth is n·a/(2c0) (exact without
disorder); the measured mean depth of the points is the ``gen_depth``
observable.  A restart every n_D = round(2c0·t_D/a) generations re-lays
generations n_D, 2n_D, ... on the regular lattice (:mod:`..formulae.characteristics`),
*before* they are observed and before they give birth.

Random stream: ``STREAM_SPEED`` (4, the 4th Philox counter word) draws one
uniform per point per generation: counter (i // K, n, 0, 4), key (seed,
realisation), K columns per call as in :mod:`grainstress.formulae.uniform`.
Stream 4 is used by no other model (0: q, 1: top overload, 2: three-leg p,
3: de Gennes noises).  With Δ = 0 no number is drawn (c = c0 exactly).
The random top overload uses ``STREAM_OVERLOAD`` (1) as every model does.

Readings of section ``numerics`` (where the text leaves a choice):

* the non-intersecting cones (figure ``reseau`` (b)): the child coincides
  with the *later* parent ((x'', t'') in the figure; the mirror case is
  mirrored), which keeps x -> -x symmetry and depth increasing;
* the restart's "averaging over the nearest neighbours": a conservative
  cloud-in-cell deposit of every old point on its two nearest regular sites
  (so both force components are conserved), onto the undisordered positions
  of the same generation, at its nominal depth;
* the response is binned on x per generation (columns centred on the
  undisordered positions j + h_n); the histogram is of F_t/<F_t>_d with
  <F_t>_d = d·w_g + mean overload (exact), the negatives counted in the
  under-flow bin (``hist_negative_fraction``) and removed in
  ``hist_positive_density``.

Sandpile and pressure profile (section ``[pile]``, eq. ``eps``; the paper
runs the network in a periodic silo only, so this reading is ours).  Units
are physical, as for the network itself: x in a, t in a, and the pile
|x - x_c| <= c·(t + cap·τ0) with c = 1/tan φ, i.e. ``cap`` generations cut
off the apex and, in generations, |x - x_c| <= c_n·(t/τ0 + cap) with
c_n = ``pile_c`` = τ0/tan φ columns per generation
(:func:`formulae.pile.inside_pile`).  Readings:

* "points are grains" (section ``numerics``): a point of generation n
  receives the grain weight w_g (on F_t, at its birth, before a restart moves
  it) only if its *actual* position (x, t) = (i + n/2 + ξ, nτ0 + η) is inside
  the pile; x is taken relative to the axis and wrapped into [-W/2, W/2)
  (the silo is periodic).  Without disorder the points are the sites of the
  N = 2 staggered lattice and hold the grains of the two-leg q-model's pile
  of slope tan φ' = c0·tan φ (the same edge in columns per row); with
  disorder the surface grains are those whose crossings fall inside, so the
  number of grains of a generation fluctuates by O(1) at each edge (the
  undisordered position is not used: it is not where the grain is);
* the axis x_c is ``pile.center``, else the silo's middle column W//2, as
  for the other models; the top generation holds the grains
  |i - x_c| <= c·cap·τ0;
* the slope must not exceed the network's cone: c >= c0 (a generation spreads
  by a/2 over a depth τ0 = a/(2c0), and the force of a point reaches only the
  index cone of its descendants), so that without disorder no point outside
  the pile carries weight;
* the pressure profile (``observe.pressure``) is F_t binned on x per
  generation as the response is (columns centred on j + h_n): w(x) at the
  observe depths, moments over realisations (the ``pressure`` variable);
* the mean force per point at depth d is no longer d·w_g: ``nominal_means``
  is w_g·(number of undisordered points inside the pile in generations
  0..d-1)/W + mean overload, exact without disorder (the nominal mean of
  the histogram's u = F_t/<F_t>_d and of the runner's guard).

What the scheme gives (tests/characteristics/): the force update depends on
the speeds only (the geometry enters through the restarts and the binning),
and with independent speeds from one generation to the next the second
moment of the forces grows by about (1 + <c²><c⁻²>)/2 per generation along
each characteristic: slowly for Δ = 0.1 (the histogram with t_D = 10a
still broadens at 3000a), exponentially for Δ = 0.2 (with t_D = 10a the
relative width of F_t doubles every ~150 generations beyond ~300; without
restarts the response blows up between 50 and 100), and for large Δ the forces
overflow within a few hundred generations (overflowed values are binned as
over-flow).  For t_D = 10a, Δ = 0.1 the tail exponent is 2.02 ± 0.01 at
1000a (u >= 2), not the paper's 1.6 (see test_tail_exponent_td10.py).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING
from functools import cached_property, lru_cache

from grainstress.models.plan import ObservedPlan, nominal_means, observed_fields, pile_effects, pile_fields
from grainstress.formulae.streams import STREAM_OVERLOAD

if TYPE_CHECKING:   # plans take a validated scene; they never import the scene package
    from grainstress.scene import Scene

STREAM_SPEED = 4


@dataclass(frozen=True)
class CPlan(ObservedPlan):
    """Everything a characteristics kernel is specialised on, derived from a scene.  Hashable."""

    c0: float
    delta: float
    restart_depth: float        # t_D in a (0: never)
    restart_generations: int    # n_D (0: never)
    # sandpile (in generations) and pressure profile: see the module docstring
    pile_c: float = 0.0         # pile edge speed τ0/tan φ in columns per generation (0: no pile)
    pile_cap: int = 0           # generations cut off the apex
    pile_center: float = 0.0    # x of the pile axis, in columns
    pressure_depths: tuple[int, ...] = ()

    periodic = True
    legs = 2                    # two children per parent; row_shift(2, n) = h_n, the half-column stagger
    corr_depths = ()
    corr_max_lag = 0
    outflow = False
    fields = False

    @property
    def tau0(self) -> float:
        """a/(2c0): the depth of one generation without disorder."""
        return 0.5 / self.c0

    @property
    def row_depth(self) -> tuple[float, str]:
        """One generation lies τ0 = a/(2c0) below the previous one without disorder; a is the column spacing."""
        return self.tau0, "column_spacing"

    @property
    def random(self) -> bool:
        return self.delta > 0.0

    @property
    def uses_rng(self) -> bool:
        return self.random or self.overload.random

    def instability_hint(self) -> str:
        if not self.restart_depth:
            return ("the characteristics network without restarts broadens without bound (section 5.2): "
                    "set model.restart_depth (t_D), or lower model.delta or silo.height")
        return super().instability_hint()

    def restarts_at(self, n: int) -> bool:
        """Generation n (>= 1) is re-laid on the regular lattice."""
        return self.restart_generations > 0 and n > 0 and n % self.restart_generations == 0


    @cached_property
    def nominal_means(self) -> tuple[float, ...]:
        """<F_t> at every depth 1..height: d·w_g + mean overload, or in a pile w_g·(undisordered points
        inside the pile in generations 0..d-1)/W + mean overload (exact without disorder)."""
        if not self.pile_c:
            return super().nominal_means
        import numpy as np
        inside = np.cumsum([int(pile_inside(self, n, 0.0, 0.0).sum()) for n in range(self.height)])
        overload = nominal_means(self.overload, 0.0, self.width, self.height)
        return tuple(o + self.grain_weight * k / self.width for o, k in zip(overload, inside))


    def effects(self) -> list[str]:
        """The effects compiled into the kernels, for ``validate`` and provenance."""
        out = [f"characteristics network (section numerics): c0={self.c0:g}, Delta={self.delta:g}, "
               f"generation depth a/(2c0)={self.tau0:g}",
               "vector forces (F_x, F_t) along the characteristics (+-c, 1), local arching (fig. reseau b)",
               "boundary=periodic",
               f"precision={self.precision}",
               f"gravity={'on' if self.grain_weight else 'off'}",
               f"overload={self.overload.kind}",
               f"rng={'philox4x32-10' if self.uses_rng else 'none'}"]
        if self.random:
            out.append(f"speed c0*tan(pi/4+theta), theta uniform in +-Delta*pi/4, per point and generation "
                       f"(stream {STREAM_SPEED})")
        if self.restart_generations:
            out.append(f"restart on the regular lattice every {self.restart_generations} generations "
                       f"(t_D={self.restart_depth:g} a), cloud-in-cell deposit")
        if self.response:
            out.append(f"response channel (g_x, g_t) (source point {self.response_source}, depths "
                       f"{list(self.response_depths)}, samples {self.response_samples}, binned on x, centroid)")
        if self.profile:
            out.append("profile (F_t, F_x, point depth and arching fraction at every generation)")
        if self.hist_depths:
            out.append(f"histogram of F_t/<F_t> at depths {list(self.hist_depths)} ({self.hist_bins} bins on "
                       f"[0, {self.hist_umax:g}), negatives counted)")
        return out + pile_effects(self, "F_t")


def plan_from_scene(scene: Scene) -> CPlan:
    m = scene.model
    pile = pile_fields(scene, a=1.0)     # c = 1/tan φ in a per a ...
    if "pile_c" in pile:
        pile["pile_c"] *= m.tau0             # ... -> columns per generation
    return CPlan(
        **observed_fields(scene),
        c0=float(m.c0), delta=float(m.delta),
        restart_depth=float(m.restart_depth or 0.0), restart_generations=m.restart_generations,
        **pile,
    )


__all__ = ["CPlan", "plan_from_scene", "STREAM_SPEED", "STREAM_OVERLOAD"]


@lru_cache(maxsize=1)
def _pile_formulae():
    """The formulae of :func:`pile_inside`, bound once to float64 NumPy."""
    import numpy as np

    from grainstress.models.characteristics import formulae as chf
    from grainstress.formulae import observe, pile
    from grainstress.formulae.bind import bind_modules

    return bind_modules([chf, observe, pile], {"real": np.float64, "select": np.where, "absolute": np.abs,
                                               "floor": np.floor})


def pile_inside(plan: CPlan, n: int, xi, eta):
    """Whether the points of generation n at offsets (ξ, η) (arrays (..., W) or 0) hold a grain of the pile.

    x = (i + ⌊n/2⌋ mod W) + h_n + ξ relative to the axis, wrapped into [-W/2, W/2) (column spacings);
    depth in generations n + η/τ0; :func:`formulae.pile.inside_pile` with the edge speed c in columns per
    generation.  Float64 NumPy: the plan's exact means use it, and so does the NumPy reference kernel.
    """
    import numpy as np

    F = _pile_formulae()
    W = plan.width
    j = (np.arange(W) + (n // 2) % W) % W
    x = F.centred_x(j + np.asarray(xi, np.float64), 0.5 * (n % 2), plan.pile_center, W, True)
    t = F.generation_depth(n, np.asarray(eta, np.float64), plan.tau0)
    return F.inside_pile(x, plan.pile_c, t, float(plan.pile_cap))
