"""The 2+1-D tensorial model (``three_leg_3d``, ``random_symmetric_3d``) as one kernel plan.

State per realisation: one layer of (F_t, F_x, F_y)[W (y)][W (x)] per row (σzz, σxz, σyz), and,
when a response is observed, the layer of the weightless response channel (g_t, g_x, g_y), which
shares the coefficients of the loaded channel (a unit vertical force at the source grain of the
top row).  Both kinds reduce to the per-grain coefficients (d_t, d_h, η) of the emission rule
:mod:`grainstress.models.tensorial3d.formulae.emission`, so one kernel per backend serves them:

* three-leg: h_k = tan ψ·f_k (``parallel``), d_t = 1 - p with p fixed (a constant) or
  p = p_M·u per grain;
* random symmetric: d_t, d_h constants, η = c0²(1 + σ√3(2u - 1)) per grain (or c0² when σ = 0).

Random streams (layer keying of :mod:`grainstress.formulae.uniform`: counter
(i // K, t, d + 2^8·j, stream), key (seed, realisation)):

* ``STREAM_OVERLOAD`` (1): the random top overload of F_t, row 0, draw 0 (as the 2+1-D q-model);
* ``STREAM_P`` (2): the three-leg p of grain (i, j) of row t, draw 0 (as the 2D three-leg model);
* ``STREAM_ETA`` (3): the random symmetric noise u of grain (i, j) of row t, draw 0.

The disorder-free response (``three_leg_3d``, fixed p) is the 2+1-D wave equation's: a ring at
r = c0·t about the source, with c0 = √((1 - p)/2)·tan ψ, over a negative interior.  Exactly on
the lattice, Σ R = 1 and Σ |r|²R = (1 - p)·t² = 2(c0 t/tan ψ)² column² at every depth t (the
continuum's ∫r²∂_tG = 2c0²t², a ring at c0 t whose inside is negative: ∂_t of the paper's
G ∝ (c0²t² - r²)^(-1/2)); see ``grainstress/theory/NOTES.md`` and :mod:`grainstress.theory.tensorial3d`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from grainstress.formulae.layer_stars import STARS, Star
from grainstress.formulae.streams import STREAM_OVERLOAD
from grainstress.models.plan import ObservedPlan, base_effects, observed_fields

if TYPE_CHECKING:   # plans take a validated scene; they never import the scene package
    from grainstress.scene import Scene

STREAM_P = 2
STREAM_ETA = 3


@dataclass(frozen=True)
class T3Plan(ObservedPlan):
    """Everything a 2+1-D tensorial kernel is specialised on, derived from a scene.  Hashable.

    Shapes (B realisations of a batch, W = ``width``, H = ``height``): F_t, F_x, F_y, g_t, g_x, g_y:
    (B, W, W) per row, [realisation][y][x]; observables as :class:`grainstress.models.q3d.plan.Q3Plan`'s
    (profile, histogram, response_xy/response_radial, centroid, corr_radial) plus ``profile_shear_xy``
    (H, 2), ``response_r2`` (H,) and ``response_shear_radial`` (len(response_depths), W // 2).
    """

    periodic: bool
    kind: str
    lattice: str                # "square" | "triangular" (formulae/layer_stars.py)
    tan_psi: float
    parallel: bool              # three-leg rule h_k = tan ψ f_k; else h_k from d_h and η
    p_law: str                  # "fixed" | "uniform" (three-leg), "" (random symmetric)
    p_value: float              # fixed p, or p_M
    c0sq: float                 # η of the mean coefficients (three-leg: (1 - p̄)tan²ψ/2)
    eta_amp: float              # σ√3 of the random symmetric noise (0: η constant)
    spread_t: float             # d_t (three-leg with random p: drawn per grain; this is its mean)
    spread_h: float             # d_h
    response_source_y: int
    corr_depths: tuple[int, ...]
    corr_max_lag: int

    row_period = 1              # the leg offsets do not depend on the row (no stacking shift)

    @property
    def star(self) -> Star:
        return STARS[self.lattice]

    @property
    def legs(self) -> int:
        """Children per parent: the vertical leg and the n inclined ones."""
        return self.star.n + 1

    @property
    def r(self) -> float:
        """τ/a = 1/tan ψ."""
        return 1.0 / self.tan_psi

    @property
    def random_p(self) -> bool:
        return self.p_law == "uniform"

    @property
    def random_eta(self) -> bool:
        return self.eta_amp > 0.0

    @property
    def uses_rng(self) -> bool:
        return self.random_p or self.random_eta or self.overload.random

    @property
    def c0(self) -> float:
        """The bare cone √η of the mean coefficients (physical units: a speed c moves c/tan ψ columns per row)."""
        return math.sqrt(self.c0sq)

    @property
    def row_sites(self) -> int:
        return self.width * self.width

    @property
    def response_radii(self) -> int:
        return self.width // 2

    @property
    def sample_dims(self) -> tuple[str, ...]:
        return ("sample", "response_depth", "y", "x")

    def layer_shift(self, t: int) -> float:
        """The axial shift of row t: 0, the layers are stacked simply (:mod:`grainstress.formulae.layer_stars`)."""
        return 0.0

    def extra_coords(self) -> dict:
        """The coordinates of the 2+1-D dims: y, the axis of centroid_xy and profile_shear_xy (0 = x, 1 = y:
        numbers, as every coordinate of a results file), the radial bins (inner radii)."""
        return {"y": np.arange(self.width), "axis": np.array([0, 1]),
                "radius": np.arange(self.response_radii), "corr_radius": np.arange(self.corr_max_lag + 1)}

    def features(self) -> set[str]:
        """Optional effects a backend must implement (none: every backend runs the whole model)."""
        return set()

    def effects(self) -> list[str]:
        """The effects compiled into the kernels, for ``validate`` and provenance."""
        n = self.star.n
        if self.kind == "three_leg_3d":
            p = (f"p uniform in [0, {self.p_value:g}] per grain (stream {STREAM_P})" if self.random_p
                 else f"p={self.p_value:g}")
            model = f"three-leg 2+1-D, {self.lattice} lattice (1 + {n} legs), {p}, tan_psi={self.tan_psi:g}, c0={self.c0:.6g}"
        else:
            eta = (f"eta=c0^2(1+v), c0={self.c0:g}, v uniform, sigma*sqrt(3)={self.eta_amp:g} (stream {STREAM_ETA})"
                   if self.random_eta else f"eta=c0^2={self.c0sq:g}")
            model = (f"random symmetric 2+1-D, {self.lattice} lattice (1 + {n} legs), {eta}, "
                     f"spread_t={self.spread_t:g}, spread_h={self.spread_h:g}, tan_psi={self.tan_psi:g}")
        out = [model, f"tensorial state (F_t, F_x, F_y) per grain, layers {self.width}x{self.width}, "
                      f"closure sigma_xx = sigma_yy", *base_effects(self)]
        if self.response:
            out.append(f"response channel (g_t, g_x, g_y) (source ({self.response_source}, {self.response_source_y}), "
                       f"depths {list(self.response_depths)}, samples {self.response_samples}, radial average, "
                       f"centroid, sum of r^2 g_t, radial shear)")
        if self.profile:
            out.append("profile (mean, variance of F_t, F_x and F_y at every depth)")
        if self.hist_depths:
            out.append(f"histogram of sigma_zz/<sigma_zz> at depths {list(self.hist_depths)} "
                       f"({self.hist_bins} bins on [0, {self.hist_umax:g}); negatives counted apart)")
        if self.corr_depths:
            out.append(f"correlation C(r) of F_t at depths {list(self.corr_depths)}, radii 0..{self.corr_max_lag}")
        return out


def plan_from_scene(scene: "Scene") -> T3Plan:
    """The 2+1-D tensorial plan of ``scene`` (``model.kind`` is ``three_leg_3d`` or ``random_symmetric_3d``)."""
    m, obs, W = scene.model, scene.observe, scene.silo.width
    corr, resp = obs.correlation, obs.response
    t2 = m.tan_psi * m.tan_psi
    if m.kind == "three_leg_3d":
        p_law = m.p.kind
        p_value = float(m.p.value if p_law == "fixed" else m.p.p_max)
        spread_t = 1.0 - (p_value if p_law == "fixed" else 0.5 * p_value)
        coef = dict(parallel=True, p_law=p_law, p_value=p_value, c0sq=0.5 * spread_t * t2, eta_amp=0.0,
                    spread_t=spread_t, spread_h=1.0)
    else:
        coef = dict(parallel=False, p_law="", p_value=0.0, c0sq=float(m.c0) ** 2,
                    eta_amp=math.sqrt(3.0) * float(m.sigma), spread_t=float(m.spread_t), spread_h=float(m.spread_h))
    return T3Plan(
        **observed_fields(scene), periodic=scene.silo.boundary == "periodic", kind=m.kind, lattice=m.lattice,
        tan_psi=float(m.tan_psi), **coef,
        response_source_y=W // 2 if resp is None or resp.source_y is None else resp.source_y,
        corr_depths=tuple(obs.depths) if corr else (),
        corr_max_lag=corr.max_lag if corr else 0,
    )


__all__ = ["T3Plan", "plan_from_scene", "STREAM_OVERLOAD", "STREAM_P", "STREAM_ETA"]
