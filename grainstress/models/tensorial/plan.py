"""The tensorial models (three-leg, de Gennes and its presets) as one kernel plan.

State per realisation: two rows (F_t, F_x)[width] (σzz and σxz, eqs.
``equiF1``/``equiF2``), and, when a response is observed, two rows of the
weightless response channel (g_t, g_x), which shares the coefficients of the
loaded channel (a unit vertical force at the source column of the top row).

Every kind reduces to the same per-grain coefficients (d_t, d_x, η, η', μ, μ')
of the emission rule :mod:`grainstress.models.tensorial.formulae.emission`, so one kernel per
backend serves them all:

* three-leg, fixed p: constants d_t = 1 - p, d_x = 1, η = (1 - p)tan²ψ, η' = 1;
* three-leg, p uniform in [0, p_M]: d_t and η drawn per grain from p
  (:func:`formulae.tensorial.three_leg_spread`, ``three_leg_eta``);
* de Gennes family: d_t, d_x constants and each of η, η', μ, μ' a
  :class:`Coef` (constant, random or side-textured).

Random streams (the 4th Philox counter word; the counter is
(column block, row, draw, stream) as in :mod:`grainstress.formulae.uniform`):

* ``STREAM_OVERLOAD`` (1, shared with the q-model): the random top overload of
  F_t, row 0, draw 0;
* ``STREAM_P`` (2): the three-leg p of grain (row t, column i), draw 0;
* ``STREAM_COEF`` (3): the de Gennes noises.  Noise slot s (0 η, 1 η', 2 μ,
  3 μ') uses draw indices 2s (u1) and 2s + 1 (u2, gaussian only).  A
  coefficient that ``shares`` another one uses that one's slot.  With
  correlation lengths ℓ_x = ``corr_columns``, ℓ_t = ``corr_rows`` the noise of
  grain (t, i) is the draw of the *block* (t // ℓ_t, i // ℓ_x): the Philox row
  word is t // ℓ_t and the column index is i // ℓ_x (so ℓ = 1 is per grain).  A ``band``
  coefficient reads its M phases u_n at column indices n = 0..M-1 of its draw (one set per
  block of rows and realisation; :func:`formulae.noise.noise_band`).

Stream 0 (the q draws) is never used by a tensorial model.

``no_tension`` ("" unless the scene sets ``model.no_tension``): the rule of
:mod:`grainstress.models.tensorial.formulae.emission` for legs that would pull; "" compiles
to the kernels without it.  It draws no random number.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from grainstress.models.plan import ObservedPlan, base_effects, observed_fields, pile_effects, pile_fields
from grainstress.models.tensorial.scene import COEFFICIENTS
from grainstress.formulae.streams import STREAM_OVERLOAD

if TYPE_CHECKING:   # plans take a validated scene; they never import the scene package
    from grainstress.scene import Scene

STREAM_P = 2
STREAM_COEF = 3
SLOTS = {name: s for s, name in enumerate(COEFFICIENTS)}
DRAWS_PER_SLOT = 2


@dataclass(frozen=True)
class Coef:
    """One coefficient field of eqs. ``equiF1bis``/``equiF2bis``, resolved.

    ``kind``: ``constant`` (value ``mean``), ``random`` (mean + scale·v, v of
    ``law`` with amplitude ``sigma``, gaussian clipped at ``zmax``, drawn in
    noise ``slot``) or ``side`` (mean·sign(i - centre)).
    """

    name: str
    kind: str
    mean: float
    scale: float = 0.0
    law: str = ""
    sigma: float = 0.0
    zmax: float = 0.0
    slot: int = -1
    centre: int = 0
    modes: int = 0             # band law: Fourier modes n = 1..modes (formulae/noise.py: noise_band)

    @property
    def is_zero(self) -> bool:
        """An absent term: compiled out of the flux (it costs nothing)."""
        return self.kind == "constant" and self.mean == 0.0

    @property
    def draws(self) -> tuple[int, ...]:
        """Draw indices of stream ``STREAM_COEF`` this coefficient reads."""
        if self.kind != "random":
            return ()
        n = 2 if self.law == "gaussian" else 1
        return tuple(DRAWS_PER_SLOT * self.slot + j for j in range(n))

    def describe(self) -> str:
        if self.kind == "constant":
            return f"{self.name}={self.mean:g}"
        if self.kind == "side":
            return f"{self.name}={self.mean:g}*sign(x-{self.centre})"
        return (f"{self.name}={self.mean:g}+{self.scale:g}*v[{self.law}, sigma={self.sigma:g}"
                f"{f', clip={self.zmax:g}' if self.law == 'gaussian' else ''}"
                f"{f', modes 1..{self.modes}' if self.law == 'band' else ''}, slot {self.slot}]")


def resolve_coef(name: str, c, width: int) -> Coef:
    if c.kind == "constant":
        return Coef(name, "constant", float(c.value))
    if c.kind == "side":
        return Coef(name, "side", float(c.value), centre=width // 2 if c.centre is None else c.centre)
    return Coef(name, "random", float(c.mean), scale=float(c.amplitude), law=c.distribution,
                sigma=float(c.sigma), zmax=float(c.zmax) if c.distribution == "gaussian" else 0.0,
                slot=SLOTS[c.shares if c.shares is not None else name],
                modes=int(c.modes or 0) if c.distribution == "band" else 0)


@dataclass(frozen=True)
class TPlan(ObservedPlan):
    """Everything a tensorial kernel is specialised on, derived from a scene.  Hashable.

    Shapes: F_t, F_x, g_t, g_x: (batch, width).  Observables as in
    :class:`grainstress.models.q.plan.QPlan`, plus the shear ones listed in
    :mod:`grainstress.observables.layout`.
    """

    periodic: bool
    kind: str
    tan_psi: float
    spread_t: float            # d_t (three-leg with random p: its mean 1 - p_M/2; drawn per grain)
    spread_x: float            # d_x
    coefs: tuple[Coef, ...]    # η, η', μ, μ' (three-leg with random p: η is drawn per grain)
    p_law: str                 # "" (de Gennes family) | "fixed" | "uniform"
    p_value: float             # fixed p, or p_M
    corr_rows: int
    corr_columns: int
    corr_depths: tuple[int, ...]
    corr_max_lag: int
    outflow: bool
    fields: bool
    # sandpile geometry (a = 1 column: the legs reach i-1, i, i+1) and pressure profile
    pile_c: float = 0.0             # pile edge speed in columns per row (0: no pile)
    pile_cap: int = 0
    pile_center: float = 0.0
    pressure_depths: tuple[int, ...] = ()
    # no-tension rule (formulae/emission.py): "" (none: the kernels compile without it), "open_legs", "arch"
    no_tension: str = ""
    # band law: realisations 2k, 2k + 1 draw the phases of pair k, the second shifted by 1/2 (v -> -v)
    antithetic: bool = False

    legs = 3                   # three children per parent (used for batch sizing and row shifts)

    @property
    def observer_bytes_per_realisation(self) -> int:
        """The sigma_xz bin counts (int32, bins + 2 per histogram depth) of every realisation."""
        return 4 * (self.hist_bins + 2) * len(self.hist_depths)

    @property
    def r(self) -> float:
        """τ/a = 1/tan ψ."""
        return 1.0 / self.tan_psi

    @property
    def tan2(self) -> float:
        return self.tan_psi * self.tan_psi

    @property
    def random_p(self) -> bool:
        return self.p_law == "uniform"

    @property
    def coef(self) -> dict[str, Coef]:
        return {c.name: c for c in self.coefs}

    @property
    def noise_slots(self) -> tuple[int, ...]:
        return tuple(sorted({c.slot for c in self.coefs if c.kind == "random"}))

    @property
    def uses_rng(self) -> bool:
        return self.random_p or bool(self.noise_slots) or self.overload.random

    @property
    def c0(self) -> float:
        """The bare cone √(η·η') of the mean constant/central coefficients (physical units)."""
        c = self.coef
        return math.sqrt(max(c["eta"].mean * c["eta_prime"].mean, 0.0))


    def column_draws(self) -> tuple:
        """The STREAM_COEF draw indices read per grain or noise column (every random law but ``band``), sorted."""
        return tuple(sorted({d for c in self.coefs if c.law != "band" for d in c.draws}))

    def band_noises(self) -> tuple:
        """(draw index, modes M) of each band noise, sorted by draw (a noise shared by two coefficients once)."""
        return tuple(sorted({(c.draws[0], c.modes) for c in self.coefs if c.kind == "random" and c.law == "band"}))

    def features(self) -> set[str]:
        """Optional effects a backend must implement (the ``features`` of the tensorial registry entry):
        ``band-limited noise`` (a coefficient of law ``band``, with or without antithetic pairs), run by
        NumPy, Warp and Taichi (every backend now; kept so that a backend without it is refused by name)."""
        return {"band-limited noise"} if any(c.law == "band" for c in self.coefs) else set()

    def effects(self) -> list[str]:
        """The effects compiled into the kernels, for ``validate`` and provenance."""
        if self.p_law == "uniform":
            model = f"three-leg, p uniform in [0, {self.p_value:g}] per grain, tan_psi={self.tan_psi:g}"
        elif self.p_law == "fixed":
            model = f"three-leg, p={self.p_value:g}, tan_psi={self.tan_psi:g}, c0={self.c0:.6g}"
        else:
            model = (f"{self.kind}: " + ", ".join(c.describe() for c in self.coefs)
                     + f", spread_t={self.spread_t:g}, spread_x={self.spread_x:g}, tan_psi={self.tan_psi:g}")
        out = [model,
               "tensorial state (F_t, F_x) per grain, conservative emission to 3 children",
               *base_effects(self)]
        if self.noise_slots:
            out.append(f"noise slots {list(self.noise_slots)} (stream {STREAM_COEF}), correlation "
                       f"{self.corr_columns} columns x {self.corr_rows} rows")
        if self.antithetic:
            out.append("antithetic pairs: realisations 2k and 2k+1 see the band noises v and -v")
        if self.random_p:
            out.append(f"p per grain (stream {STREAM_P})")
        if self.no_tension == "open_legs":
            out.append("no tension (open_legs): a leg that would pull opens, the grain's (F_t, F_x) goes down its "
                       "two remaining legs (first moment of F_t kept), or down one outer leg outside the lattice cone")
        elif self.no_tension == "arch":
            out.append("no tension (arch): where a leg would pull, the grain's (F_t, F_x) goes down the opposite "
                       "outer leg alone")
        if self.no_tension and self.response:
            out.append("response channel: the tangent response (the loaded channel's no-tension decisions)")
        if self.response:
            out.append(f"response channel (g_t, g_x) (source column {self.response_source}, depths "
                       f"{list(self.response_depths)}, samples {self.response_samples}, centroid, peaks)")
        if self.profile:
            out.append("profile (mean, variance of F_t and F_x at every depth)")
        if self.hist_depths:
            out.append(f"histograms of sigma_zz/<sigma_zz> and sigma_xz/<sigma_zz> at depths "
                       f"{list(self.hist_depths)} ({self.hist_bins} bins)")
        if self.corr_depths:
            out.append(f"correlation C(x) of F_t at depths {list(self.corr_depths)}, lags 0..{self.corr_max_lag}")
        if self.outflow:
            out.append("outflow of F_t and F_x through open sides")
        if self.fields:
            out.append("full fields of F_t (and g_t) (first realisations)")
        out += pile_effects(self, "F_t")
        return out


def plan_from_scene(scene: Scene) -> TPlan:
    m = scene.model
    W = scene.silo.width
    if m.kind == "three_leg":
        p_law = m.p.kind
        p_value = float(m.p.value if p_law == "fixed" else m.p.p_max)
        spread_t = 1.0 - (p_value if p_law == "fixed" else 0.5 * p_value)
        spread_x, corr_rows, corr_columns = 1.0, 1, 1
    else:
        p_law, p_value = "", 0.0
        spread_t, spread_x = float(m.spread_t), float(m.spread_x)
        corr_rows, corr_columns = m.corr_rows, m.corr_columns
    coefs = tuple(resolve_coef(n, c, W) for n, c in m.coefficients().items())
    obs = scene.observe
    corr = obs.correlation
    return TPlan(
        **observed_fields(scene), periodic=scene.silo.boundary == "periodic",
        kind=m.kind, tan_psi=float(m.tan_psi),
        spread_t=spread_t, spread_x=spread_x, coefs=coefs, p_law=p_law, p_value=p_value,
        corr_rows=corr_rows, corr_columns=corr_columns,
        corr_depths=tuple(obs.depths) if corr else (),
        corr_max_lag=corr.max_lag if corr else 0,
        outflow=obs.outflow,
        fields=obs.fields,
        **pile_fields(scene, a=1.0),
        no_tension=m.no_tension or "",
        antithetic=bool(getattr(m, "antithetic", False)),
    )


__all__ = ["TPlan", "Coef", "plan_from_scene", "STREAM_OVERLOAD", "STREAM_P", "STREAM_COEF", "SLOTS",
           "DRAWS_PER_SLOT"]
