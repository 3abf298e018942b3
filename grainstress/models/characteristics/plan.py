"""The characteristics network (section ``numerics``) as one kernel plan: :class:`CPlan`, what every
backend's kernel of the network is specialised on, decoded once from the scene.

State per realisation and point i of generation n: the offsets (ξ, η) from the undisordered place
(i + n/2, n·τ0), τ0 = a/(2c0), the force (F_x, F_t) of the loaded channel and, with a response, (g_x,
g_t) of the weightless response channel, which shares the network and the speeds.  Depth d is
generation n = d - 1.  A restart every n_D = round(2c0·t_D/a) generations re-lays the points on the
regular lattice before they are observed and give birth.  Speeds are drawn on ``STREAM_SPEED`` (4,
used by no other model), one uniform per point and generation, K columns per Philox call as in
:mod:`grainstress.formulae.uniform`; with Δ = 0 nothing is drawn.

Where the paper leaves a choice, this plan reads it so: the child of two crossing cones coincides with
the later parent (x -> -x symmetric, depth increasing); the default restart deposits each point
cloud-in-cell on its two nearest regular sites (both force components conserved), and the scene may ask
for another reading (``restart_rule``, ``restart_shear``, ``restart_at``: models/characteristics/scene.py;
``restart_spec`` is what the kernels specialise on, None for the default); the response and
the pressure profile are binned on x per generation; the histogram is of F_t/<F_t>_d with the exact
nominal mean (``nominal_means``), negatives in the under-flow bin.  Sandpile (``[pile]``, eq. ``eps``;
our reading, the paper runs a periodic silo only): a point receives w_g only if its actual position
lies inside |x - x_c| <= c·(t + cap·τ0), in generations ``pile_c`` = τ0/tan φ columns per generation,
and the slope must not exceed the network's cone (c >= c0).  What the scheme gives (moment growth,
tail exponent): benchmarks/RESULTS.md.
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
    # the restart's reading (scene keys model.restart, restart_shear, restart_at; see models/characteristics/scene.py)
    restart_rule: str = "cic"               # "cic" | "cic_staggered" | "nearest" | "nearest_conservative"
    restart_shear: str = "average"          # "average" | "reset": F_x of the re-laid points
    restart_at: str = "generations"         # "generations" (every n_D) | "depth" (per realisation)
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
        """Generation n (>= 1) is re-laid on the regular lattice (``restart_at = "depth"``: may be, each
        realisation decides from its generation's mean depth)."""
        if self.restart_at == "depth":
            return self.restart_generations > 0 and n > 0
        return self.restart_generations > 0 and n > 0 and n % self.restart_generations == 0

    @property
    def restart_plain(self) -> bool:
        """The default reading (cloud-in-cell on the generation's sites, F_x averaged, every n_D generations):
        the kernels of the plain scheme; any other reading compiles the restart variants in."""
        return (self.restart_rule, self.restart_shear, self.restart_at) == ("cic", "average", "generations")

    @property
    def restart_spec(self):
        """What the restart variants are specialised on: None for the plain scheme, else
        (rule, reset F_x, per-realisation depth test)."""
        if self.restart_plain or not self.restart_generations:
            return None
        return (self.restart_rule, self.restart_shear == "reset", self.restart_at == "depth")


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
            if self.restart_plain:
                out.append(f"restart on the regular lattice every {self.restart_generations} generations "
                           f"(t_D={self.restart_depth:g} a), cloud-in-cell deposit")
            else:
                when = (f"every {self.restart_generations} generations" if self.restart_at == "generations" else
                        "when a realisation's mean generation depth reaches the next multiple of t_D")
                out.append(f"restart on the regular lattice {when} (t_D={self.restart_depth:g} a), "
                           f"reading {self.restart_rule}, F_x {self.restart_shear}")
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
        **dict(zip(("restart_rule", "restart_shear", "restart_at"), m.restart_reading)),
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
