"""Pieces every model plan shares: the fields decoded from the scene (geometry, load, seed, the
observables), the nominal mean force per depth, and the effects every kernel lists first."""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

from grainstress.backends.precision import Precision
from grainstress.models.options import Overload


def nominal_means(overload: Overload, grain_weight: float, width: int, height: int) -> tuple[float, ...]:
    """<vertical force> at depths 1..height: d·w_g plus the mean overload per column.

    Exact for periodic sides, where the vertical force is conserved row by row.
    """
    mean_ov = overload.mean_per_column(width)
    return tuple(d * grain_weight + mean_ov for d in range(1, height + 1))


def pile_effects(plan, quantity: str) -> list[str]:
    """The sandpile and pressure-profile lines of ``effects`` (``quantity``: "w" or "F_t")."""
    out = []
    if plan.pile_c:
        out.append(f"sandpile: edge speed {plan.pile_c:g} columns/row, cap {plan.pile_cap}, "
                   f"axis x = {plan.pile_center:g}")
    if plan.pressure_depths:
        out.append(f"pressure profile {quantity}(x) at depths {list(plan.pressure_depths)}")
    return out


def base_effects(plan) -> list[str]:
    """The effects listed first for every model: sides, precision, gravity, overload, RNG."""
    return [f"boundary={'periodic' if plan.periodic else 'open'}",
            f"precision={plan.precision}",
            f"gravity={'on' if plan.grain_weight else 'off'}",
            f"overload={plan.overload.kind}",
            f"rng={plan.rng if plan.uses_rng else 'none'}"]


@dataclass(frozen=True)
class ObservedPlan:
    """What every model's kernel plan holds: geometry, load, seed and the observables asked for.

    Depths are 1-based (depth d is row d-1).  Frozen and hashable: kernels are cached on plans.
    """

    width: int
    height: int
    precision: Precision        # run.precision, as a value object (a str: "float32" | "float64")
    grain_weight: float
    overload: Overload
    seed: int
    rng: str                   # run.rng: "philox4x32-10" | "philox4x32-7"
    profile: bool
    hist_depths: tuple[int, ...]
    hist_bins: int
    hist_umax: float
    response: bool
    response_source: int
    response_depths: tuple[int, ...]
    response_samples: int

    @property
    def observer_bytes_per_realisation(self) -> int:
        """Per-realisation observer buffers beyond the rows the runner counts (batch sizing)."""
        return 0

    @property
    def row_sites(self) -> int:
        """Grains per row: the width (2D rows; a 2+1-D plan's layer has width² of them)."""
        return self.width

    @property
    def sample_dims(self) -> tuple[str, ...]:
        """The dims of ``response_samples`` (one unaveraged response row per response depth)."""
        return ("sample", "response_depth", "x")

    def extra_coords(self) -> dict:
        """Coordinates of the dims only this model's outputs have (:func:`grainstress.observables.layout.coords`)."""
        return {}

    @property
    def row_depth(self) -> tuple[float, str]:
        """(depth from one row to the next, its unit): one ``row_spacing`` (the paper's τ) on the lattices.  The
        ``t`` coordinate of results files is (d - 1) times it (:func:`grainstress.observables.layout.physical_coords`)."""
        return 1.0, "row_spacing"

    def instability_hint(self) -> str:
        """What to change when a batch's results are not finite or lost to rounding (the guard)."""
        return "lower the disorder or silo.height, or run in float64 (run.precision)"

    @cached_property
    def nominal_means(self) -> tuple[float, ...]:
        """<vertical force> at every depth 1..height (exact for periodic sides; in a sandpile, the mean
        over the row of the grains inside the pile so far, :func:`lattice_pile_means`)."""
        if getattr(self, "pile_c", 0.0):
            return lattice_pile_means(self)
        return nominal_means(self.overload, self.grain_weight, self.width, self.height)


def lattice_pile_means(plan) -> tuple[float, ...]:
    """<w> at depths 1..height under a sandpile on the lattice (eq. ``eps``): w_g times the grains of rows
    0..d-1 inside the pile, per column, plus the mean overload.  Exact: a periodic silo loses nothing,
    and the grains are those of :mod:`grainstress.formulae.pile` (column i of row t at x = i + s_t - x_c)."""
    import numpy as np

    from grainstress.formulae import lattice, pile
    from grainstress.formulae.bind import bind_modules

    F = bind_modules([pile, lattice], {"real": np.float64, "select": np.where, "absolute": np.abs})
    cols = np.arange(plan.width)
    grains = np.cumsum([int(F.inside_pile(F.pile_x(cols, F.row_shift(plan.legs, t), plan.pile_center),
                                          plan.pile_c, t, plan.pile_cap).sum()) for t in range(plan.height)])
    overload = nominal_means(plan.overload, 0.0, plan.width, plan.height)
    return tuple(o + plan.grain_weight * g / plan.width for o, g in zip(overload, grains))


def observed_fields(scene) -> dict:
    """The :class:`ObservedPlan` fields of ``scene``, as keyword arguments."""
    obs = scene.observe
    hist, resp = obs.histogram, obs.response
    return dict(
        width=scene.silo.width, height=scene.silo.height, precision=Precision(scene.run.precision),
        grain_weight=float(scene.load.grain_weight), overload=Overload.of(scene.load),
        seed=scene.ensemble.seed, rng=scene.run.rng, profile=obs.profile,
        hist_depths=tuple(obs.depths) if hist else (),
        hist_bins=hist.bins if hist else 0,
        hist_umax=hist.u_max if hist else 0.0,
        response=resp is not None,
        response_source=scene.response_source,
        response_depths=tuple(resp.depths) if resp else (),
        response_samples=min(resp.samples, scene.ensemble.realisations) if resp else 0,
    )


def pile_fields(scene, a: float) -> dict:
    """The sandpile fields of a plan (eq. ``eps``): the axis, the pressure depths and, with a pile, its
    edge speed ``pile_c`` = a/tan φ in columns per row (``a``: columns per lattice unit per row) and cap."""
    import math

    pile = scene.pile
    centre = scene.silo.width // 2 if pile is None or pile.center is None else pile.center
    out = {"pile_center": float(centre),
           "pressure_depths": tuple(scene.observe.depths) if scene.observe.pressure else ()}
    if pile is not None:
        out.update(pile_c=a / math.tan(math.radians(pile.slope_deg)), pile_cap=pile.cap)
    return out
