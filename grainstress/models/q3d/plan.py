"""The scalar q-model on 2+1-D lattices as a kernel plan: state, draws, effects and output dims.

State per realisation: one layer of weights w[W (y)][W (x)] per row (eq. ``liudiscret`` with N
legs, :mod:`grainstress.formulae.lattice3d`), and, when a response is observed, the layer of the
weightless response channel g (eq. ``Q1``), which shares the q's of the loaded channel.  The
compiled kernels hold two layers per channel (rows t and t + 1).

Random streams (the 4th Philox counter word; layer keying of :mod:`grainstress.formulae.uniform`,
counter (i // K, t, d + 2^8·j, stream)):

* ``STREAM_Q`` (0): the q draws of grain (i, j) of row t, draw index d < ``family.draws``, as
  a 2D grain of the same family draws them;
* ``STREAM_OVERLOAD`` (1): the random top overload, row 0, draw 0.

Units: horizontal lengths in in-layer spacings (neighbours in a layer are 1 apart), depth in rows;
weights in grain weights.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from grainstress.formulae.lattice3d import LATTICE_LEGS, ROW_PERIOD
from grainstress.formulae.streams import STREAM_OVERLOAD
from grainstress.models.plan import ObservedPlan, base_effects, observed_fields
from grainstress.models.qfamily.plan import STREAM_Q, QFamily, resolve_family

if TYPE_CHECKING:   # plans take a validated scene; they never import the scene package
    from grainstress.scene import Scene


@dataclass(frozen=True)
class Q3Plan(ObservedPlan):
    """Everything a 2+1-D q-model kernel is specialised on, derived from a scene.  Hashable.

    Shapes under this plan (B realisations of a batch, W = ``width``, H = ``height``):

    * w, g: (B, W, W) per row, [realisation][y][x];
    * profile: (H,);  histogram: (len(hist_depths), bins);
    * response_xy: (len(response_depths), W, W);  response_radial: (len(response_depths), W // 2);
    * centroid_xy: (H, 2);  centroid_r2: (H,);
    * corr_radial: (len(corr_depths), max_lag + 1);  corr_mean: (len(corr_depths),).
    """

    periodic: bool
    lattice: str                  # "square" | "triangular" (formulae/lattice3d.py)
    family: QFamily
    response_source_y: int
    corr_depths: tuple[int, ...]
    corr_max_lag: int

    @property
    def legs(self) -> int:
        return self.family.legs

    @property
    def row_period(self) -> int:
        """Rows after which the leg offsets and shifts repeat: 2 (square), 3 (triangular)."""
        return ROW_PERIOD[self.lattice]

    @property
    def row_sites(self) -> int:
        """Grains per row: W² (a layer)."""
        return self.width * self.width

    @property
    def response_radii(self) -> int:
        """Radial bins of the response: the unit annuli 0..W//2 - 1 (:mod:`grainstress.observables.radial`)."""
        return self.width // 2

    @property
    def sample_dims(self) -> tuple[str, ...]:
        return ("sample", "response_depth", "y", "x")

    def extra_coords(self) -> dict:
        """The coordinates of the 2+1-D dims: y, the centroid's axis, the radial bins (inner radii)."""
        return {"y": np.arange(self.width), "axis": np.array([0, 1]),   # 0: x, 1: y
                "radius": np.arange(self.response_radii), "corr_radius": np.arange(self.corr_max_lag + 1)}

    @property
    def uses_rng(self) -> bool:
        return self.family.draws > 0 or self.overload.random

    def features(self) -> set[str]:
        """What a backend must implement to run this plan: the 2+1-D model has only its core, but a width
        that is not a whole number of Philox blocks (``ragged Philox blocks``) is not run by Warp."""
        return {"ragged Philox blocks"} if self.width % self.precision.columns_per_call else set()

    def effects(self) -> list[str]:
        """The effects compiled into the kernels, for ``validate`` and provenance."""
        out = [f"2+1-D q-model, {self.lattice} lattice N={self.legs}, layers {self.width}x{self.width}, "
               f"q={self.family.describe()}, draws/grain={self.family.draws}", *base_effects(self)]
        if self.response:
            out.append(f"response channel (source ({self.response_source}, {self.response_source_y}), depths "
                       f"{list(self.response_depths)}, samples {self.response_samples}, radial average, centroid)")
        if self.profile:
            out.append("profile (mean, variance of w at every depth)")
        if self.hist_depths:
            out.append(f"histogram of w/<w> at depths {list(self.hist_depths)} "
                       f"({self.hist_bins} bins on [0, {self.hist_umax:g}))")
        if self.corr_depths:
            out.append(f"correlation C(r) at depths {list(self.corr_depths)}, radii 0..{self.corr_max_lag}")
        return out


def plan_from_scene(scene: "Scene") -> Q3Plan:
    """The 2+1-D q-model's plan of ``scene`` (a scene whose ``model.kind`` is ``q3d``)."""
    obs, m, W = scene.observe, scene.model, scene.silo.width
    corr, resp = obs.correlation, obs.response
    return Q3Plan(
        **observed_fields(scene),
        periodic=scene.silo.boundary == "periodic",
        lattice=m.lattice,
        family=resolve_family(m.q, LATTICE_LEGS[m.lattice]),
        response_source_y=W // 2 if resp is None or resp.source_y is None else resp.source_y,
        corr_depths=tuple(obs.depths) if corr else (),
        corr_max_lag=corr.max_lag if corr else 0,
    )


__all__ = ["Q3Plan", "plan_from_scene", "STREAM_Q", "STREAM_OVERLOAD"]
